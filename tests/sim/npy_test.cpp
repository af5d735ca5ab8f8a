#include "pace/sim/npy.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

namespace pace::sim {
namespace {

TEST(NpyTest, HeaderIsNumpyVersionOneAlignedTo64) {
  NpyArray a{"<f4", {2, 3}, std::vector<uint8_t>(24, 0)};
  const std::vector<uint8_t> bytes = EncodeNpy(a);
  ASSERT_GE(bytes.size(), 10u);
  EXPECT_EQ(std::memcmp(bytes.data(), "\x93NUMPY\x01\x00", 8), 0);
  const size_t header_len = bytes[8] | (bytes[9] << 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);
  const std::string header(bytes.begin() + 10, bytes.begin() + 10 + header_len);
  EXPECT_EQ(header.rfind("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", 0), 0u) << header;
  EXPECT_EQ(header.back(), '\n');
  EXPECT_EQ(bytes.size(), 10 + header_len + 24);
}

TEST(NpyTest, OneDimensionalShapeHasTrailingComma) {
  const std::vector<uint8_t> bytes = EncodeNpy({"<i4", {5}, std::vector<uint8_t>(20, 0)});
  const std::string text(bytes.begin(), bytes.end());
  EXPECT_NE(text.find("'shape': (5, )"), std::string::npos);
}

TEST(NpyTest, RoundTrip) {
  NpyArray a{"|i1", {2, 2}, {0xFF, 0x00, 0x01, 0xFF}};
  auto back = DecodeNpy(EncodeNpy(a));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->descr, "|i1");
  EXPECT_EQ(back->shape, (std::vector<int64_t>{2, 2}));
  EXPECT_EQ(back->data, a.data);
  EXPECT_FALSE(DecodeNpy({1, 2, 3}).ok());
}

TEST(NpyTest, Crc32MatchesZlib) {
  // zlib.crc32(b"123456789") == 0xCBF43926, the standard CRC-32 check value.
  const char* s = "123456789";
  EXPECT_EQ(Crc32(reinterpret_cast<const uint8_t*>(s), 9), 0xCBF43926u);
  // Incremental use gives the same value.
  EXPECT_EQ(Crc32(reinterpret_cast<const uint8_t*>(s) + 4, 5, Crc32(reinterpret_cast<const uint8_t*>(s), 4)),
            0xCBF43926u);
}

}  // namespace
}  // namespace pace::sim
