#include "pace/sim/ros_map.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

namespace pace::sim {
namespace {

const char* kYaml =
    "image: room.pgm\n"
    "resolution: 0.5   # metres per pixel\n"
    "origin: [-1.0, -2.0, 0.0]\n"
    "negate: 0\n"
    "occupied_thresh: 0.65\n"
    "free_thresh: 0.196\n";

TEST(RosMapTest, ParsesMapServerYaml) {
  auto y = ParseMapYaml(kYaml);
  ASSERT_TRUE(y.ok()) << y.status().ToString();
  EXPECT_EQ(y->image, "room.pgm");
  EXPECT_DOUBLE_EQ(y->resolution, 0.5);
  EXPECT_DOUBLE_EQ(y->origin[1], -2.0);
  EXPECT_EQ(y->mode, "trinary");
}

TEST(RosMapTest, BadYamlNamesTheLine) {
  auto unknown = ParseMapYaml("image: a.pgm\ncolour: red\n", "m.yaml");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("m.yaml:2: unknown key \"colour\""), std::string::npos);
  auto origin = ParseMapYaml("image: a.pgm\nresolution: 0.1\norigin: [1, 2]\n", "m.yaml");
  ASSERT_FALSE(origin.ok());
  EXPECT_NE(origin.status().message().find("m.yaml:3: origin must have 3 numbers"), std::string::npos);
  auto missing = ParseMapYaml("image: a.pgm\nresolution: 0.1\norigin: [1, 2, 0]\n", "m.yaml");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("missing key \"occupied_thresh\""), std::string::npos);
  auto res = ParseMapYaml("resolution: -3\n", "m.yaml");
  EXPECT_NE(res.status().message().find("m.yaml:1: resolution must be a number > 0"), std::string::npos);
  auto garbage = ParseMapYaml("just words\n", "m.yaml");
  EXPECT_NE(garbage.status().message().find("m.yaml:1: expected \"key: value\""), std::string::npos);
}

// 6 x 5 map (rows top to bottom): a border of walls (0) around free pixels (254) with one wall pixel in the
// middle, i.e. a 4 x 3 free room with a 1-pixel pillar.
std::string AsciiPgm() {
  return "P2\n# test map\n6 5\n255\n"
         "0 0 0 0 0 0\n"
         "0 254 254 254 254 0\n"
         "0 254 0 254 254 0\n"
         "0 254 254 254 254 0\n"
         "0 0 0 0 0 0\n";
}

TEST(RosMapTest, RoomWithPillarBecomesRectangleWithSquareHole) {
  auto y = ParseMapYaml(kYaml);
  const std::string text = AsciiPgm();
  auto img = ParsePgm(std::vector<uint8_t>(text.begin(), text.end()));
  ASSERT_TRUE(img.ok()) << img.status().ToString();
  EXPECT_EQ(img->width, 6);
  auto w = WorldFromRosMap(*y, *img);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  // Free pixels: columns 1..4, image rows 1..3, i.e. grid x in [1, 5), y in [1, 4) pixels; at 0.5 m from
  // origin (-1, -2): x in [-0.5, 1.5], y in [-1.5, 0.0]. Area 2 x 1.5 = 3 m^2 minus the 0.25 m^2 pillar at
  // image (row 2, col 2): x in [0, 0.5], y in [-1, -0.5].
  EXPECT_EQ(w->outer().size(), 4u);
  ASSERT_EQ(w->holes().size(), 1u);
  EXPECT_EQ(w->holes()[0].size(), 4u);
  EXPECT_NEAR(SignedArea(w->outer()), 3.0, 1e-12);
  EXPECT_NEAR(SignedArea(w->holes()[0]), -0.25, 1e-12);
  EXPECT_EQ(w->min_corner(), Eigen::Vector2d(-0.5, -1.5));
  EXPECT_FALSE(w->Contains({0.25, -0.75}));  // inside the pillar
  EXPECT_TRUE(w->Contains({1.0, -0.25}));
}

TEST(RosMapTest, BinaryPgmAndFileImport) {
  const std::string dir = ::testing::TempDir();
  {
    std::ofstream y(dir + "/room.yaml");
    y << kYaml;
    std::ofstream p(dir + "/room.pgm", std::ios::binary);
    p << "P5\n6 5\n255\n";
    const std::string ascii = AsciiPgm();
    auto img = ParsePgm(std::vector<uint8_t>(ascii.begin(), ascii.end()));
    for (uint16_t v : img->pixels) p.put(static_cast<char>(v));
  }
  auto w = ImportRosMap(dir + "/room.yaml");
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_EQ(w->holes().size(), 1u);
  EXPECT_EQ(w->name(), "room");
  std::remove((dir + "/room.yaml").c_str());
  std::remove((dir + "/room.pgm").c_str());
}

TEST(RosMapTest, BadPgmIsRejected) {
  const std::string notpgm = "P6\n1 1\n255\n";
  EXPECT_FALSE(ParsePgm(std::vector<uint8_t>(notpgm.begin(), notpgm.end())).ok());
  const std::string truncated = "P5\n4 4\n255\nab";
  auto t = ParsePgm(std::vector<uint8_t>(truncated.begin(), truncated.end()), "t.pgm");
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("t.pgm: truncated pixel data"), std::string::npos);
  EXPECT_EQ(ImportRosMap("/nonexistent/map.yaml").status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace pace::sim
