#include "pace/sim/world.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "test_worlds.h"

namespace pace::sim {
namespace {

TEST(WorldTest, CreateOrientsOuterCounterClockwiseAndHolesClockwise) {
  auto w = World::Create({{0, 0}, {0, 10}, {10, 10}, {10, 0}}, {{{4, 4}, {6, 4}, {6, 6}, {4, 6}}});
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_GT(SignedArea(w->outer()), 0);
  EXPECT_LT(SignedArea(w->holes()[0]), 0);
  EXPECT_EQ(w->num_vertices(), 8);
  EXPECT_TRUE(w->Contains({1, 1}));
  EXPECT_FALSE(w->Contains({5, 5}));  // inside the hole
  EXPECT_FALSE(w->Contains({11, 5}));
}

TEST(WorldTest, DiscCollisionAgainstWallsAndHoles) {
  const World w = testing::Rectangle(0, 0, 10, 4);
  EXPECT_FALSE(w.DiscCollides({5, 2}, 0.3));    // 2 m from the nearest wall
  EXPECT_TRUE(w.DiscCollides({5, 0.25}, 0.3));  // 0.25 m from y = 0
  EXPECT_TRUE(w.DiscCollides({-1, 2}, 0.3));    // outside
  EXPECT_DOUBLE_EQ(w.DistanceToBoundary({5, 1}), 1.0);
}

TEST(WorldTest, JsonRoundTripIsExact) {
  auto w = World::Create({{0.1, 0.2}, {3.3, 0.0}, {1.7, 2.9}}, {}, "tri");
  ASSERT_TRUE(w.ok());
  w->set_meta_json(R"({"id":3})");
  const std::string text = WorldToJson(*w);
  auto back = WorldFromJson(text);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->outer(), w->outer());
  EXPECT_EQ(back->name(), "tri");
  EXPECT_EQ(WorldToJson(*back), text);  // same bytes
}

TEST(WorldTest, SaveAndLoadFile) {
  const std::string path = ::testing::TempDir() + "/world_test_square.json";
  ASSERT_TRUE(SaveWorldJson(testing::Rectangle(0, 0, 2, 2), path).ok());
  auto w = LoadWorldJson(path);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_EQ(w->outer().size(), 4u);
  std::remove(path.c_str());
}

TEST(WorldTest, BadWorldFilesGiveClearErrors) {
  auto self =
      WorldFromJson(R"({"format":"pace.world","version":1,"outer":[[0,0],[2,2],[2,0],[0,2]]})", "bow.json");
  ASSERT_FALSE(self.ok());
  EXPECT_EQ(self.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(self.status().message().find("bow.json: outer: edges 0 and 2 intersect"), std::string::npos)
      << self.status().message();

  auto few = WorldFromJson(R"({"format":"pace.world","version":1,"outer":[[0,0],[1,0]]})", "two.json");
  ASSERT_FALSE(few.ok());
  EXPECT_NE(few.status().message().find("2 vertices; a polygon needs at least 3"), std::string::npos);

  auto junk = WorldFromJson("{not json", "junk.json");
  ASSERT_FALSE(junk.ok());
  EXPECT_NE(junk.status().message().find("junk.json: not valid JSON"), std::string::npos);

  auto format = WorldFromJson(R"({"format":"other","version":1,"outer":[]})", "f.json");
  ASSERT_FALSE(format.ok());
  EXPECT_NE(format.status().message().find("\"format\" must be \"pace.world\""), std::string::npos);

  // Found by the world fuzz target: a "format" that is not a string threw out of the reader.
  auto nested = WorldFromJson(R"({"format":{"format":"pace.world","version":1,"name2ed":7}})", "n.json");
  ASSERT_FALSE(nested.ok());
  EXPECT_EQ(nested.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(nested.status().message().find("\"format\" must be \"pace.world\""), std::string::npos);

  auto point =
      WorldFromJson(R"({"format":"pace.world","version":1,"outer":[[0,0],[1,"a"],[0,1]]})", "p.json");
  ASSERT_FALSE(point.ok());
  EXPECT_NE(point.status().message().find("outer[1] must be [x, y]"), std::string::npos);

  auto hole_out = World::Create({{0, 0}, {4, 0}, {4, 4}, {0, 4}}, {{{5, 5}, {6, 5}, {6, 6}}});
  ASSERT_FALSE(hole_out.ok());
  EXPECT_NE(hole_out.status().message().find("holes[0] lies outside"), std::string::npos);

  EXPECT_EQ(LoadWorldJson("/nonexistent/w.json").status().code(), StatusCode::kNotFound);
}

TEST(WorldTest, SegmentVisibleAroundTheLCorner) {
  const World w = testing::LShape();
  EXPECT_TRUE(w.SegmentVisible({1, 1}, {9, 1}));   // along the horizontal arm
  EXPECT_FALSE(w.SegmentVisible({1, 1}, {9, 9}));  // cuts through the wall corner at (8, 2)
  EXPECT_TRUE(w.SegmentVisible({9, 1}, {9, 9}));   // along the vertical arm
}

}  // namespace
}  // namespace pace::sim
