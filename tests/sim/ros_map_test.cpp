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
  // Found by the ros_map fuzz target: an origin 2e33 m away was accepted and the import then failed with
  // INTERNAL ("no outer boundary"). Far origins and coarse resolutions are refused where they are read.
  auto far = ParseMapYaml(
      "image: a.pgm\nresolution: 0.5\norigin: [-2222222222222222222222222222222221.0, -2.0, 0.0]\n",
      "m.yaml");
  ASSERT_FALSE(far.ok());
  EXPECT_EQ(far.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(far.status().message().find("m.yaml:3: origin x and y must be within +-1e6 m"), std::string::npos)
      << far.status().message();
  auto coarse = ParseMapYaml("resolution: 1e9\n", "m.yaml");
  EXPECT_NE(coarse.status().message().find("m.yaml:1: resolution must be a number > 0 and <= 100"),
            std::string::npos);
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

// Found by tests/fuzz (ros_map): a 20-byte header declaring 20000 x 20000 pixels made ParsePgm allocate
// 800 MB (16-bit) before it looked for the pixels, and ImportRosMap took seconds per such file; the
// pixel data must now be there first. 20000 * 20000 * 2 bytes = 800000000.
TEST(RosMapTest, HugeDeclaredSizeWithoutPixelsIsRejectedBeforeAllocating) {
  const std::string binary = "P5\n20000 20000\n65535\n";
  auto b = ParsePgm(std::vector<uint8_t>(binary.begin(), binary.end()), "big.pgm");
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(b.status().message().find(
                "big.pgm: truncated pixel data (20000 x 20000 pixels need 800000000 bytes, 0 follow)"),
            std::string::npos)
      << b.status().message();
  // ASCII: each of the 400000000 pixels needs a digit and a separator (2 * n - 1 bytes); 4 follow.
  const std::string ascii = "P2\n20000 20000\n255\n0 0\n";
  auto a = ParsePgm(std::vector<uint8_t>(ascii.begin(), ascii.end()), "big.pgm");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("need 799999999 bytes, 4 follow"), std::string::npos)
      << a.status().message();
}

// Found by tests/fuzz (ros_map): strtol read "4294967297" as a long and the cast to int wrapped it to 1, and
// "6x" was read as 6; header numbers are now whole decimal tokens in range.
TEST(RosMapTest, HeaderNumbersMustBeWholeDecimalTokens) {
  for (const std::string& text : {std::string("P5\n4294967297 1\n255\nA"), std::string("P5\n6x 5\n255\n"),
                                  std::string("P5\n1 -1\n255\nA")}) {
    auto img = ParsePgm(std::vector<uint8_t>(text.begin(), text.end()), "h.pgm");
    ASSERT_FALSE(img.ok()) << text;
    EXPECT_NE(img.status().message().find("h.pgm: bad size"), std::string::npos) << img.status().message();
  }
  const std::string maxval = "P5\n1 1\n65536\nAB";
  auto m = ParsePgm(std::vector<uint8_t>(maxval.begin(), maxval.end()), "h.pgm");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("h.pgm: bad maxval 65536"), std::string::npos);
}

// A walled corridor inside unexplored space, as map_saver writes it (254 free, 0 occupied, 205 unknown).
// 12 x 8 pixels (rows top to bottom), 0.5 m, origin (-1, -2): a wall ring in columns 1..7, rows 1..4 around a
// 5 x 2 corridor (columns 2..6, rows 2..3); every other pixel is 205.
std::string CorridorPgm() {
  std::string t = "P2\n12 8\n255\n";
  for (int row = 0; row < 8; ++row) {
    for (int col = 0; col < 12; ++col) {
      const bool ring = col >= 1 && col <= 7 && row >= 1 && row <= 4;
      const bool corridor = col >= 2 && col <= 6 && row >= 2 && row <= 3;
      t += std::to_string(corridor ? 254 : ring ? 0 : 205) + (col == 11 ? "\n" : " ");
    }
  }
  return t;
}

// free_thresh 0.25: p(205) = (255 - 205) / 255 = 0.1961 < 0.25, so unknown counts as free; p(254) = 1/255 is
// free, p(0) = 1 > 0.65 occupied.
const char* kCorridorYaml =
    "image: corridor.pgm\n"
    "resolution: 0.5\n"
    "origin: [-1.0, -2.0, 0.0]\n"
    "negate: 0\n"
    "occupied_thresh: 0.65\n"
    "free_thresh: 0.25\n";

// Expected regions, by hand (gy = 7 - row, x = -1 + 0.5 gx, y = -2 + 0.5 gy):
// - corridor: columns 2..6 -> x in [0, 2.5); rows 2..3 -> gy 4..5 -> y in [0, 1): a 2.5 m x 1 m rectangle,
//   4 vertices, no hole, 10 pixels;
// - outside: the whole image x in [-1, 5), y in [-2, 2) (24 m^2) minus the wall ring as one hole,
// columns 1..7
//   -> x in [-0.5, 3), rows 1..4 -> gy 3..6 -> y in [-0.5, 1.5) (7 m^2): 96 - 28 = 68 pixels = 17 m^2. It is
//   the largest region.
TEST(RosMapTest, UnknownValueCountsAsFreeOnlyAboveItsP) {
  RosMapYaml y = *ParseMapYaml(kCorridorYaml);
  EXPECT_TRUE(RosMapPixelIsFree(y, 255, 205));
  y.free_thresh = 0.196;  // map_saver's default: 0.196 < 0.19608 = p(205)
  EXPECT_FALSE(RosMapPixelIsFree(y, 255, 205));
  EXPECT_TRUE(RosMapPixelIsFree(y, 255, 254));
  y.free_thresh = 0.25;
  y.negate = 1;  // p(205) = 205 / 255 = 0.804
  EXPECT_FALSE(RosMapPixelIsFree(y, 255, 205));
  y.negate = 0;
  y.mode = "raw";  // 205 > 100: unknown
  EXPECT_FALSE(RosMapPixelIsFree(y, 255, 205));
}

TEST(RosMapTest, StartPicksTheCorridorInsideUnknownCountedAsFree) {
  auto y = ParseMapYaml(kCorridorYaml);
  ASSERT_TRUE(y.ok()) << y.status().ToString();
  const std::string text = CorridorPgm();
  auto img = ParsePgm(std::vector<uint8_t>(text.begin(), text.end()));
  ASSERT_TRUE(img.ok()) << img.status().ToString();

  RosMapOptions options;
  options.start = Eigen::Vector2d(1.0, 0.5);  // corridor pixel column 4, row 2
  std::vector<std::string> warnings;
  auto w = WorldFromRosMap(*y, *img, "corridor", options, &warnings);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_EQ(w->outer().size(), 4u);
  EXPECT_TRUE(w->holes().empty());
  EXPECT_NEAR(SignedArea(w->outer()), 2.5, 1e-12);
  EXPECT_EQ(w->min_corner(), Eigen::Vector2d(0.0, 0.0));
  EXPECT_EQ(w->max_corner(), Eigen::Vector2d(2.5, 1.0));
  EXPECT_TRUE(w->Contains({1.0, 0.5}));
  EXPECT_FALSE(w->Contains({4.5, 1.5}));  // outside the walls
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("free_thresh 0.25 makes pixel value 205 (map_saver's unknown) free"),
            std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[0].find("(p = (255 - 205) / 255 = 0.1961 < 0.25); 68 pixels"), std::string::npos)
      << warnings[0];

  // A start on a wall pixel (row 4, y in [-0.5, 0)): 0.1 m from the corridor, 0.4 m from the outside.
  options.start = Eigen::Vector2d(1.0, -0.1);
  auto near = WorldFromRosMap(*y, *img, "corridor", options);
  ASSERT_TRUE(near.ok()) << near.status().ToString();
  EXPECT_NEAR(SignedArea(near->outer()), 2.5, 1e-12);

  // A start in the unknown outside keeps that region.
  options.start = Eigen::Vector2d(4.5, 1.5);
  auto outside = WorldFromRosMap(*y, *img, "corridor", options);
  ASSERT_TRUE(outside.ok()) << outside.status().ToString();
  EXPECT_NEAR(SignedArea(outside->outer()), 24.0, 1e-12);

  // No free pixel within the radius: an error naming the start.
  options.start = Eigen::Vector2d(20.0, 20.0);
  auto far = WorldFromRosMap(*y, *img, "corridor", options);
  ASSERT_FALSE(far.ok());
  EXPECT_EQ(far.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(far.status().message().find("start (20, 20) is in no free region: no free pixel within 0.5 m"),
            std::string::npos)
      << far.status().message();
  options.start = Eigen::Vector2d(1.0, -0.1);
  options.start_search_radius_m = 0.0;  // the wall pixel itself only
  EXPECT_FALSE(WorldFromRosMap(*y, *img, "corridor", options).ok());
}

TEST(RosMapTest, WithoutStartTheLargestRegionStays) {
  auto y = ParseMapYaml(kCorridorYaml);
  const std::string text = CorridorPgm();
  auto img = ParsePgm(std::vector<uint8_t>(text.begin(), text.end()));
  std::vector<std::string> warnings;
  auto w = WorldFromRosMap(*y, *img, "corridor", {}, &warnings);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  // The outside (68 pixels) beats the corridor (10): the image rectangle with the wall ring as its hole.
  EXPECT_EQ(w->outer().size(), 4u);
  EXPECT_NEAR(SignedArea(w->outer()), 24.0, 1e-12);
  ASSERT_EQ(w->holes().size(), 1u);
  EXPECT_NEAR(SignedArea(w->holes()[0]), -7.0, 1e-12);
  EXPECT_FALSE(w->Contains({1.0, 0.5}));  // the corridor is inside the hole
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("the largest one kept may be the outside of the map; give a start"),
            std::string::npos)
      << warnings[0];

  // map_saver's own free_thresh 0.196 keeps 205 unknown: no warning, and the corridor is the only region.
  RosMapYaml strict = *y;
  strict.free_thresh = 0.196;
  warnings.clear();
  auto only = WorldFromRosMap(strict, *img, "corridor", {}, &warnings);
  ASSERT_TRUE(only.ok()) << only.status().ToString();
  EXPECT_NEAR(SignedArea(only->outer()), 2.5, 1e-12);
  EXPECT_TRUE(warnings.empty());
}

TEST(RosMapTest, FileImportPassesStartAndPrefixesWarnings) {
  const std::string dir = ::testing::TempDir();
  {
    std::ofstream y(dir + "/corridor.yaml");
    y << kCorridorYaml;
    std::ofstream p(dir + "/corridor.pgm", std::ios::binary);
    p << CorridorPgm();
  }
  const std::string path = dir + "/corridor.yaml";
  RosMapOptions options;
  options.start = Eigen::Vector2d(1.0, 0.5);
  std::vector<std::string> warnings;
  auto w = ImportRosMap(path, options, &warnings);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_NEAR(SignedArea(w->outer()), 2.5, 1e-12);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].rfind(path + ": ros map: free_thresh 0.25", 0), 0u) << warnings[0];
  options.start = Eigen::Vector2d(-30.0, 0.0);
  auto bad = ImportRosMap(path, options);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message().rfind(path + ": ros map: start (-30, 0) is in no free region", 0), 0u)
      << bad.status().message();
  std::remove((dir + "/corridor.yaml").c_str());
  std::remove((dir + "/corridor.pgm").c_str());
}

}  // namespace
}  // namespace pace::sim
