// The evaluation's two forecast paths give the same forecasts, and a case (e) episode runs with one.
// Model: the random-weight fixture exported by models.make_test_model (real architecture and format).
#include <gtest/gtest.h>

#include <thread>

#include "pace/nav/episode.h"
#include "pace/nav/forecast_sources.h"
#include "pace/server/server.h"

namespace pace::nav {
namespace {

std::string ModelDir() { return std::string(PACE_BINARY_DIR) + "/test_model/model"; }

// An L-shaped corridor, 2 m wide: along +x from x = -1 to 9, then up +y to y = 9; the path runs on the
// centre lines (0, 0) -> (8, 0) -> (8, 8), a 90 degree left turn.
struct LWorld {
  sim::World world;
  sim::Path path;
  sim::PathTurns turns;
};
LWorld MakeL() {
  LWorld l;
  l.world = *sim::World::Create({{-1, -1}, {9, -1}, {9, 9}, {7, 9}, {7, 1}, {-1, 1}});
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i <= 80; ++i) pts.emplace_back(i * 0.1, 0.0);
  for (int i = 1; i <= 80; ++i) pts.emplace_back(8.0, i * 0.1);
  l.path = *sim::Path::FromPoints(pts);
  l.turns = sim::DetectTurns(l.path, {});
  return l;
}

// Real queries: the Level-1 map and the oracle's instructions at a pose on the path.
ForecastQuery QueryAt(const LWorld& l, double s) {
  const Eigen::Vector2d p = l.path.PointAt(s);
  const Pose2D pose{p.x(), p.y(), l.path.HeadingAt(s)};
  sim::LidarConfig lidar;
  OccupancyGrid l1 = sim::SimulateLevel1(l.world, pose, lidar);
  OccupancyGrid l2 = sim::ComputeLevel2(l.world, pose, l1, lidar, {});
  StatusOr<sim::OracleResult> o = sim::RunOracle(l.path, l.turns, pose, l1, l2, {});
  EXPECT_TRUE(o.ok());
  return {l1, o->instructions, o->g1};
}

TEST(NavForecastTest, InProcessAndServerGiveTheSameForecasts) {
  server::ServerConfig sc;
  sc.listen = "127.0.0.1:0";
  sc.metrics_listen = "";
  sc.model_path = ModelDir();
  sc.intra_op_threads = 1;
  auto srv = server::PaceServer::Start(sc);
  ASSERT_TRUE(srv.ok()) << srv.status().ToString();
  ASSERT_TRUE((*srv)->WaitUntilReady(std::chrono::seconds(120)).ok());

  auto remote = RemoteForecaster::Create("127.0.0.1:" + std::to_string((*srv)->port()));
  ASSERT_TRUE(remote.ok()) << remote.status().ToString();
  InProcessOptions o;
  o.model_dir = ModelDir();
  o.max_batch_size = 1;  // one query per forward pass, as the sequential calls to the server below
  auto local = InProcessForecaster::Create(o);
  ASSERT_TRUE(local.ok()) << local.status().ToString();

  const LWorld l = MakeL();
  int instructed = 0;
  for (double s : {0.0, 4.0, 7.5, 11.0}) {
    const ForecastQuery q = QueryAt(l, s);
    instructed += !q.instructions.empty() && q.instructions[0].direction == Direction::kLeft;
    StatusOr<Forecast> a = (*local)->Predict(q);
    StatusOr<Forecast> b = (*remote)->Predict(q);
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    ASSERT_TRUE(b.ok()) << b.status().ToString();
    // Same model, precision and batch size: the same argmax classes cell for cell, the same subgoal (the
    // wire carries it as a double) and the same model version.
    EXPECT_EQ(a->level2, b->level2) << "s = " << s;
    EXPECT_NEAR(a->subgoal.x(), b->subgoal.x(), 1e-6);
    EXPECT_NEAR(a->subgoal.y(), b->subgoal.y(), 1e-6);
    EXPECT_NEAR(a->subgoal_confidence, b->subgoal_confidence, 1e-6);
    EXPECT_EQ(a->model_version, b->model_version);
  }
  EXPECT_GE(instructed, 2);  // the queries carried the left turn (not just "straight")
  (*srv)->Shutdown();
}

TEST(NavForecastTest, CaseEEpisodeRunsWithTheInProcessForecaster) {
  InProcessOptions o;
  o.model_dir = ModelDir();
  auto local = InProcessForecaster::Create(o);
  ASSERT_TRUE(local.ok()) << local.status().ToString();
  const LWorld l = MakeL();
  EpisodeConfig config;
  config.max_speed_mps = 2.0;
  config.level2_period_steps = 5;
  config.time_limit_factor = 1.0;  // 16 m / 2 m/s + 5 s = 13 s: at most 130 periods, 26 forecasts
  config.time_limit_margin_s = 5.0;
  EpisodeSpec spec{&l.world, &l.path, &l.turns, NavCase::kE, 3};
  StatusOr<EpisodeResult> r = RunEpisode(spec, config, local->get());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  // Random weights: no claim about success, but exactly one outcome, and one forecast per 5 periods
  // while the goal was not yet in view (forecasts are still made then; only G2 is dropped).
  EXPECT_EQ(int(r->success) + int(r->collided) + int(r->timed_out), 1);
  EXPECT_EQ(r->forecasts, (r->steps + 4) / 5);
  EXPECT_GT(r->forecasts, 0);
}

}  // namespace
}  // namespace pace::nav
