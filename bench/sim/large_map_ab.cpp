// The large-map scans timed with whichever sim sources this file is compiled against, so that
// compare_large_map.sh can run an older commit's and this tree's side by side in one script (pace_sim_bench
// cannot: it uses functions older commits lack). Uses only functions every version has.
//
//   large_map_ab LEVEL2_POSES   -> one line: edges, median ComputeVisibility / CastScan over 64 viewpoints,
//                                  median ComputeLevel2 over the first LEVEL2_POSES of them
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "pace/sim/level2.h"
#include "pace/sim/lidar.h"
#include "pace/sim/visibility.h"
#include "test_worlds.h"

int main(int argc, char** argv) {
  const int level2_poses = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  const pace::sim::World world = pace::sim::testing::GridMapHall();
  const std::vector<pace::Pose2D> poses = pace::sim::testing::FreePoses(world, 3, 64, 0.3);
  const pace::sim::LidarConfig lidar;
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  std::vector<double> vis, scan, l2;
  for (size_t i = 0; i < poses.size(); ++i) {
    auto t0 = Clock::now();
    const auto v = pace::sim::ComputeVisibility(world, poses[i].position());
    auto t1 = Clock::now();
    vis.push_back(ms(t0, t1));
    t0 = Clock::now();
    const auto s = pace::sim::CastScan(world, poses[i].position(), poses[i].theta, lidar);
    t1 = Clock::now();
    scan.push_back(ms(t0, t1));
    if (static_cast<int>(i) < level2_poses) {
      const auto g1 = pace::sim::SimulateLevel1(world, poses[i], lidar);
      t0 = Clock::now();
      const auto g2 = pace::sim::ComputeLevel2(world, poses[i], g1, lidar, {});
      t1 = Clock::now();
      l2.push_back(ms(t0, t1));
    }
  }
  auto median = [](std::vector<double> x) {
    std::sort(x.begin(), x.end());
    return x[x.size() / 2];
  };
  std::printf(
      "edges %d | ComputeVisibility %.2f ms | CastScan %.2f ms | ComputeLevel2 %.1f ms (first %zu poses)\n",
      world.num_vertices(), median(vis), median(scan), median(l2), l2.size());
  return 0;
}
