// The C++ instruction encoding against the shared vectors (the Python side checks the same file).
#include "pace/models/encoding.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <string>

namespace pace::models {
namespace {

std::string SourceDir() { return PACE_SOURCE_DIR; }

TEST(EncodingTest, LayoutConstants) {
  // 3 slots x (3 direction + 6 severity + 3 distance) = 36.
  EXPECT_EQ(kSlotSize, 12);
  EXPECT_EQ(kEncodingSize, 36);
  EXPECT_EQ(kSeverityOffset, 3);
  EXPECT_EQ(kDistanceOffset, 9);
}

TEST(EncodingTest, SharedVectors) {
  std::ifstream f(SourceDir() + "/models/encoding_vectors.json");
  ASSERT_TRUE(f) << "cannot open models/encoding_vectors.json (source dir " << SourceDir() << ")";
  nlohmann::json doc = nlohmann::json::parse(f);
  ASSERT_EQ(doc["encoding_size"].get<int>(), kEncodingSize);
  ASSERT_GE(doc["cases"].size(), 5u);
  for (const auto& c : doc["cases"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    std::vector<Instruction> list;
    for (const auto& t : c["instructions"]) {
      Instruction in;
      in.direction = static_cast<Direction>(t[0].get<int>());
      in.severity = t[1].get<int>();
      in.distance = static_cast<DistanceBin>(t[2].get<int>());
      list.push_back(in);
    }
    Encoding expected{};
    for (const auto& i : c["ones"]) expected[i.get<int>()] = 1.0f;
    EXPECT_EQ(EncodeInstructions(list), expected);
  }
}

TEST(EncodingTest, ValidateAndEncodeRefusesIncompleteOrTooMany) {
  Instruction in;
  in.direction = Direction::kLeft;
  in.distance = DistanceBin::kShort;
  EXPECT_EQ(ValidateAndEncode({in}).status().message(),
            "instructions[0]: instruction: severity is unspecified (expected 1..6)");
  in.severity = 3;
  EXPECT_TRUE(ValidateAndEncode({in}).ok());
  EXPECT_FALSE(ValidateAndEncode({in, in, in, in}).ok());
}

}  // namespace
}  // namespace pace::models
