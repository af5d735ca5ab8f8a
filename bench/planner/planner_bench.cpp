// Log-MPPI planner benchmarks. Case names carry rollouts / horizon steps / threads, e.g.
// BM_LogMppiIteration/1024/100/1 = one Plan() call (one Log-MPPI iteration: sampling, rollouts, all cost
// terms, weights, update, smoothing, shift) with 1024 rollouts x 100 steps on one thread.
//   pace_planner_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>

#include "pace/planner/cost_terms.h"
#include "pace/planner/costmap.h"
#include "pace/planner/goal_field.h"
#include "pace/planner/log_mppi.h"
#include "pace/planner/motion_model.h"
#include "pace/planner/noise.h"
#include "pace/planner/presets.h"

namespace pace::planner {
namespace {

// The standard 240 x 240 Level-1 raster: a 2 m corridor along +x turning left at x = 8 m, unknown
// beyond 10 m, so rollouts see lethal, band, free, unknown and outside-map cells.
OccupancyGrid BenchGrid() {
  OccupancyGrid g = OccupancyGrid::Filled(240, 240, 0.1f, kFree);
  for (int r = 0; r < 240; ++r) {
    for (int c = 0; c < 240; ++c) {
      const Eigen::Vector2d p = g.CellCenter(r, c);
      const bool corridor =
          (std::fabs(p.y()) < 1.0 && p.x() < 9.0) || (p.x() > 7.0 && p.x() < 9.0 && p.y() > -1.0);
      g.Set(r, c, p.x() > 10.0 ? kUnknown : (corridor ? kFree : kOccupied));
    }
  }
  return g;
}

const Costmap& BenchCostmap() {
  static const Costmap map = *Costmap::FromGrids(BenchGrid(), nullptr, CostmapConfig{});
  return map;
}

void BM_LogMppiIteration(benchmark::State& state) {
  PlannerConfig cfg;
  cfg.num_rollouts = static_cast<int>(state.range(0));
  cfg.horizon_steps = static_cast<int>(state.range(1));
  cfg.num_threads = static_cast<int>(state.range(2));
  auto planner = LogMppiPlanner::Create(cfg);
  if (!planner.ok()) {
    state.SkipWithError(planner.status().ToString().c_str());
    return;
  }
  const Costmap& map = BenchCostmap();
  const Subgoals goals{{8.0, 6.0}, std::nullopt};
  PlanResult result;
  const PlannerState robot{{0.0, 0.0, 0.0}, {1.5, 0.0}};
  for (auto _ : state) {
    Status s = (*planner)->Plan(robot, map, goals, &result);
    benchmark::DoNotOptimize(result.command);
    if (!s.ok()) state.SkipWithError(s.ToString().c_str());
  }
  state.counters["rollout_steps_per_s"] =
      benchmark::Counter(static_cast<double>(cfg.num_rollouts) * cfg.horizon_steps,
                         benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_LogMppiIteration)
    ->ArgsProduct({{256, 1024, 2048}, {100}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One Plan() call per robot preset on one thread, top speed 3 m/s: BM_LogMppiPreset/<preset index> at
// 1024 x 100 (the target's size, whatever the preset's horizon), BM_LogMppiPresetShipped/<preset index> at
// the preset's own horizon (40 steps but for ideal-unicycle's 100; presets.h). Index into RobotPresets()
// (0 paper-car, 1 f1tenth, 2 diff-drive, 3 ideal-unicycle). The car models add the yaw-rate (tan) pass and,
// with rate limits, the step averages (motion_model.h); the braking term runs for every preset with a
// deceleration limit.
void PlanPreset(benchmark::State& state, bool shipped_horizon) {
  const RobotPreset& preset = RobotPresets().at(static_cast<size_t>(state.range(0)));
  PlannerConfig cfg;
  preset.ApplyTo(cfg, 3.0);
  if (!shipped_horizon) cfg.horizon_steps = 100;
  auto planner = LogMppiPlanner::Create(cfg);
  if (!planner.ok()) {
    state.SkipWithError(planner.status().ToString().c_str());
    return;
  }
  state.SetLabel(preset.name);
  const Costmap& map = BenchCostmap();
  const Subgoals goals{{8.0, 6.0}, std::nullopt};
  PlanResult result;
  const PlannerState robot{{0.0, 0.0, 0.0}, {1.5, 0.0}, 0.0};
  for (auto _ : state) {
    Status s = (*planner)->Plan(robot, map, goals, &result);
    benchmark::DoNotOptimize(result.command);
    if (!s.ok()) state.SkipWithError(s.ToString().c_str());
  }
}
void BM_LogMppiPreset(benchmark::State& state) { PlanPreset(state, /*shipped_horizon=*/false); }
void BM_LogMppiPresetShipped(benchmark::State& state) { PlanPreset(state, /*shipped_horizon=*/true); }
BENCHMARK(BM_LogMppiPreset)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LogMppiPresetShipped)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

// Geodesic goal field on the bench map: range(0) = downsample, range(1) = 1 for G1 only, 2 for G1 + G2.
void BM_GoalField(benchmark::State& state) {
  GoalFieldConfig cfg;
  cfg.downsample = static_cast<int>(state.range(0));
  GoalField field(cfg);
  const Costmap& map = BenchCostmap();
  GoalGeometry goals;
  goals.g1x = 6.0f;
  goals.g1y = 0.0f;
  if (state.range(1) == 2) {
    goals.has_g2 = true;
    goals.g2x = 8.0f;
    goals.g2y = 6.0f;
    goals.beta = 0.3f;
  }
  for (auto _ : state) {
    field.Compute(map, goals);
    benchmark::DoNotOptimize(field.CellValue(0, 0, 0));
  }
}
BENCHMARK(BM_GoalField)->ArgsProduct({{1, 2}, {1, 2}})->Unit(benchmark::kMillisecond);

// The cost alone (cost_terms.h, CostPipeline::Score on one 1024 x 100 batch): range(0) = 0 for the geodesic
// goal distance, 1 for the Euclidean one; range(1) = cost.avoidable_after_steps (0 off, 20 the presets').
// The batch is noise round (1.5 m/s, 0) rolled out for the f1tenth preset at 3 m/s (step averages, so the
// braking term runs), from the origin of the bench map.
void BM_CostPipeline(benchmark::State& state) {
  const int k = 1024, n = 100;
  const Costmap& map = BenchCostmap();
  const MotionModel model = FindRobotPreset("f1tenth")->ModelAt(3.0);
  Rollouts batch(model, 0.1, k, n);
  NormalLogNormalNoise noise(NoiseConfig{}, 1);
  noise.Sample(0, 0, k, batch.v, batch.steer);
  batch.v += 1.5f;
  batch.previous = {1.5, 0.0};
  ClampBatch(model, batch.previous, batch.dt, 0, k, batch.v, batch.steer);
  StepAverageBatch(model, batch.previous, batch.dt, batch.v, batch.steer, 0, k, batch.v_avg, batch.omega);
  RolloutBatch({}, batch.dt, batch.v_avg, batch.omega, 0, k, batch.x, batch.y, batch.theta);
  CostSettings settings;
  settings.avoidable_after_steps = static_cast<int>(state.range(1));
  CostContext ctx;
  ctx.map = &map;
  ctx.goals = MakeGoalGeometry({{8.0, 6.0}, std::nullopt}, settings);
  GoalField field;
  field.Compute(map, ctx.goals);
  if (state.range(0) == 0) ctx.field = &field;
  const CostPipeline pipeline(settings);
  for (auto _ : state) {
    pipeline.Score(ctx, batch, 0, k);
    benchmark::DoNotOptimize(batch.cost.data());
  }
}
BENCHMARK(BM_CostPipeline)->ArgsProduct({{0, 1}, {0, 20}})->Unit(benchmark::kMillisecond);

void BM_NoiseSample(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0)), n = static_cast<int>(state.range(1));
  NormalLogNormalNoise noise(NoiseConfig{}, 1);
  Eigen::ArrayXXf dv(k, n), dw(k, n);
  uint64_t it = 0;
  for (auto _ : state) {
    noise.Sample(it++, 0, k, dv, dw);
    benchmark::DoNotOptimize(dv.data());
  }
}
BENCHMARK(BM_NoiseSample)->Args({1024, 100})->Unit(benchmark::kMillisecond);

void BM_ClampAndRollout(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0)), n = static_cast<int>(state.range(1));
  Eigen::ArrayXXf v = Eigen::ArrayXXf::Constant(k, n, 1.0f), w = Eigen::ArrayXXf::Constant(k, n, 0.3f);
  Eigen::ArrayXXf x(k, n), y(k, n), th(k, n);
  for (auto _ : state) {
    ClampBatch(MotionModel{}, {}, 0.1, 0, k, v, w);
    RolloutBatch({}, 0.1, v, w, 0, k, x, y, th);
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(BM_ClampAndRollout)->Args({1024, 100})->Unit(benchmark::kMillisecond);

void BM_CostmapFromGrid(benchmark::State& state) {
  const OccupancyGrid g = BenchGrid();
  for (auto _ : state) {
    auto map = Costmap::FromGrids(g, nullptr, CostmapConfig{});
    benchmark::DoNotOptimize(map);
  }
}
BENCHMARK(BM_CostmapFromGrid)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pace::planner

BENCHMARK_MAIN();
