// Samples per second of the dataset pipeline (Level-1 + Level-2 + oracle) and of its parts, single thread,
// on generated 25-vertex worlds (link diameters 3..8, seed 1); and the scans of a large grid-traced map
// (tests/sim/test_worlds.h GridMap: what an imported SLAM map looks like), whole world against cut to range.
#include <benchmark/benchmark.h>

#include <vector>

#include "pace/sim/level2.h"
#include "pace/sim/lidar.h"
#include "pace/sim/oracle.h"
#include "pace/sim/visibility.h"
#include "pace/sim/world_generator.h"
#include "test_worlds.h"

namespace {

struct Fixture {
  std::vector<pace::sim::GeneratedWorld> worlds;
  std::vector<pace::sim::PathTurns> turns;
  Fixture() {
    pace::sim::GeneratorConfig config;
    for (int id = 0; id < 6; ++id) {
      auto g = pace::sim::GenerateWorld(config, 1, id);
      if (!g.ok()) continue;
      turns.push_back(pace::sim::DetectTurns(g->plan.path, {}));
      worlds.push_back(std::move(*g));
    }
  }
  // Pose i of 64 along world w's path.
  pace::Pose2D PoseAt(size_t w, int i) const {
    const auto& path = worlds[w].plan.path;
    const double s = path.length() * (i + 0.5) / 64.0;
    const Eigen::Vector2d p = path.PointAt(s);
    return {p.x(), p.y(), path.HeadingAt(s)};
  }
};

const Fixture& F() {
  static const Fixture f;
  return f;
}

void BM_Visibility(benchmark::State& state) {
  const Fixture& f = F();
  int i = 0;
  for (auto _ : state) {
    const size_t w = (i / 64) % f.worlds.size();
    auto v = pace::sim::ComputeVisibility(f.worlds[w].world, f.PoseAt(w, i % 64).position());
    benchmark::DoNotOptimize(v);
    ++i;
  }
}
BENCHMARK(BM_Visibility);

void BM_Level1(benchmark::State& state) {
  const Fixture& f = F();
  pace::sim::LidarConfig lidar;
  int i = 0;
  for (auto _ : state) {
    const size_t w = (i / 64) % f.worlds.size();
    auto l1 = pace::sim::SimulateLevel1(f.worlds[w].world, f.PoseAt(w, i % 64), lidar);
    benchmark::DoNotOptimize(l1);
    ++i;
  }
}
BENCHMARK(BM_Level1)->Unit(benchmark::kMicrosecond);

void BM_Level2(benchmark::State& state) {
  const Fixture& f = F();
  pace::sim::LidarConfig lidar;
  std::vector<pace::OccupancyGrid> l1s;
  int i = 0;
  int64_t scans = 0;
  for (auto _ : state) {
    const size_t w = (i / 64) % f.worlds.size();
    const pace::Pose2D pose = f.PoseAt(w, i % 64);
    state.PauseTiming();
    const pace::OccupancyGrid l1 = pace::sim::SimulateLevel1(f.worlds[w].world, pose, lidar);
    scans += static_cast<int64_t>(
        pace::sim::FrontierPoints(f.worlds[w].world,
                                  pace::sim::CastScan(f.worlds[w].world, pose.position(), pose.theta, lidar),
                                  lidar, {})
            .size());
    state.ResumeTiming();
    auto l2 = pace::sim::ComputeLevel2(f.worlds[w].world, pose, l1, lidar, {});
    benchmark::DoNotOptimize(l2);
    ++i;
  }
  state.counters["frontier_scans_per_sample"] = static_cast<double>(scans) / std::max(1, i);
}
BENCHMARK(BM_Level2)->Unit(benchmark::kMillisecond);

void BM_Oracle(benchmark::State& state) {
  const Fixture& f = F();
  pace::sim::LidarConfig lidar;
  const pace::Pose2D pose = f.PoseAt(0, 20);
  const auto l1 = pace::sim::SimulateLevel1(f.worlds[0].world, pose, lidar);
  const auto l2 = pace::sim::ComputeLevel2(f.worlds[0].world, pose, l1, lidar, {});
  for (auto _ : state) {
    auto o = pace::sim::RunOracle(f.worlds[0].plan.path, f.turns[0], pose, l1, l2, {});
    benchmark::DoNotOptimize(o);
  }
}
BENCHMARK(BM_Oracle)->Unit(benchmark::kMicrosecond);

// The whole per-sample pipeline of pace-datagen (without file writing): the number to compare with the
// 100 samples/s target.
void BM_Sample(benchmark::State& state) {
  const Fixture& f = F();
  pace::sim::LidarConfig lidar;
  int i = 0;
  for (auto _ : state) {
    const size_t w = (i / 64) % f.worlds.size();
    const pace::Pose2D pose = f.PoseAt(w, i % 64);
    const auto l1 = pace::sim::SimulateLevel1(f.worlds[w].world, pose, lidar);
    const auto l2 = pace::sim::ComputeLevel2(f.worlds[w].world, pose, l1, lidar, {});
    auto o = pace::sim::RunOracle(f.worlds[w].plan.path, f.turns[w], pose, l1, l2, {});
    benchmark::DoNotOptimize(o);
    ++i;
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(i), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Sample)->Unit(benchmark::kMillisecond);

void BM_GenerateWorld(benchmark::State& state) {
  pace::sim::GeneratorConfig config;
  int64_t id = 0;
  for (auto _ : state) {
    auto g = pace::sim::GenerateWorld(config, 99, id++);
    benchmark::DoNotOptimize(g);
  }
}
BENCHMARK(BM_GenerateWorld)->Unit(benchmark::kMillisecond)->Iterations(12);

// tests/sim/test_worlds.h GridMapHall (36 x 30 m, 4,052 edges), viewpoints in free space.
struct LargeMap {
  pace::sim::World world = pace::sim::testing::GridMapHall();
  std::vector<pace::Pose2D> poses = pace::sim::testing::FreePoses(world, 3, 64, 0.3);
};

const LargeMap& M() {
  static const LargeMap m;
  return m;
}

// Arg 0: the whole world (ComputeVisibility); 1: cut to the 12 m range (ComputeVisibilityWithin, what the
// scans use).
void BM_VisibilityLargeMap(benchmark::State& state) {
  const LargeMap& m = M();
  const pace::sim::LidarConfig lidar;
  int i = 0;
  for (auto _ : state) {
    const Eigen::Vector2d q = m.poses[i++ % m.poses.size()].position();
    auto v = state.range(0) == 0 ? pace::sim::ComputeVisibility(m.world, q)
                                 : pace::sim::ComputeVisibilityWithin(m.world, q, lidar.max_range_m);
    benchmark::DoNotOptimize(v);
  }
  state.counters["edges"] = m.world.num_vertices();
}
BENCHMARK(BM_VisibilityLargeMap)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_Level2LargeMap(benchmark::State& state) {
  const LargeMap& m = M();
  const pace::sim::LidarConfig lidar;
  int i = 0;
  int64_t scans = 0;
  for (auto _ : state) {
    const pace::Pose2D& pose = m.poses[i++ % m.poses.size()];
    state.PauseTiming();
    const pace::OccupancyGrid l1 = pace::sim::SimulateLevel1(m.world, pose, lidar);
    scans += static_cast<int64_t>(
        pace::sim::FrontierPoints(m.world, pace::sim::CastScan(m.world, pose.position(), pose.theta, lidar),
                                  lidar, {})
            .size());
    state.ResumeTiming();
    auto l2 = pace::sim::ComputeLevel2(m.world, pose, l1, lidar, {});
    benchmark::DoNotOptimize(l2);
  }
  state.counters["frontier_scans_per_sample"] = static_cast<double>(scans) / std::max(1, i);
}
BENCHMARK(BM_Level2LargeMap)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
