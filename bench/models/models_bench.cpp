// Forecaster inference latency in C++ (both networks, one forward pass) for batch 1, 4, 8, 16, fp32 and
// bf16, with the achieved GFLOP/s; and the machine's own 3x3-convolution throughput as the yardstick
// (batch 8, 64 channels, 120 x 120; bench/results/models-bench/README.md compares the model's throughput with
// it).
//
//   pace_models_bench [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
//   PACE_MODEL_DIR=... pace_models_bench       # another exported model
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdlib>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "pace/models/runtime.h"

namespace {

std::string ModelDir() {
  const char* env = std::getenv("PACE_MODEL_DIR");
  return env ? env : PACE_DEFAULT_MODEL_DIR;
}

double MacsPerSample() {
  std::ifstream f(ModelDir() + "/model.json");
  auto j = nlohmann::json::parse(f, nullptr, false);
  return j.is_discarded() ? 0.0 : j.value("macs_per_sample", 0.0);
}

// max_forward_batch 4 is the runtime's default (larger batches run in chunks of 4); 0 = one pass.
pace::models::ForecasterRuntime* Runtime(pace::models::Precision p, int max_forward_batch = 4) {
  static std::map<std::pair<int, int>, std::unique_ptr<pace::models::ForecasterRuntime>> loaded;
  auto& slot = loaded[{static_cast<int>(p), max_forward_batch}];
  if (!slot) {
    pace::models::RuntimeOptions o;
    o.model_dir = ModelDir();
    o.precision = p;
    o.max_forward_batch = max_forward_batch;
    o.intra_op_threads = 2;
    auto rt = pace::models::ForecasterRuntime::Load(o);
    if (!rt.ok()) return nullptr;
    slot = *std::move(rt);
  }
  return slot.get();
}

pace::models::ForecastInput Input() {
  pace::models::ForecastInput in;
  in.level1 = pace::OccupancyGrid::Filled(240, 240, 0.1f, pace::kUnknown);
  for (int r = 110; r < 130; ++r) {
    for (int c = 100; c < 190; ++c) in.level1.Set(r, c, pace::kFree);
  }
  pace::Instruction i;
  i.direction = pace::Direction::kRight;
  i.severity = 2;
  i.distance = pace::DistanceBin::kMedium;
  in.instructions = {i};
  return in;
}

void Forecast(benchmark::State& state, pace::models::Precision p, int max_forward_batch = 4) {
  pace::models::ForecasterRuntime* rt = Runtime(p, max_forward_batch);
  if (rt == nullptr) {
    state.SkipWithError(("cannot load " + ModelDir()).c_str());
    return;
  }
  const std::vector<pace::models::ForecastInput> batch(state.range(0), Input());
  for (auto _ : state) {
    auto out = rt->Run(batch);
    benchmark::DoNotOptimize(out);
  }
  const double macs = MacsPerSample() * state.range(0);
  state.counters["GFLOP/s"] =
      benchmark::Counter(2.0 * macs * state.iterations() / 1e9, benchmark::Counter::kIsRate);
  state.counters["samples/s"] =
      benchmark::Counter(state.range(0) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_ForecastFp32(benchmark::State& s) { Forecast(s, pace::models::Precision::kFloat32); }
void BM_ForecastBf16(benchmark::State& s) { Forecast(s, pace::models::Precision::kBFloat16); }
BENCHMARK(BM_ForecastFp32)->Arg(1)->Arg(4)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ForecastBf16)->Arg(1)->Arg(4)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime();
// The same batches in one forward pass (no chunking), to show what the chunking buys.
void BM_ForecastBf16OnePass(benchmark::State& s) { Forecast(s, pace::models::Precision::kBFloat16, 0); }
BENCHMARK(BM_ForecastBf16OnePass)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime();

// The yardstick: one 3x3 convolution, batch 8, 64 -> 64 channels at 120 x 120 (1.06 GMAC).
void Conv(benchmark::State& state, bool bf16) {
  at::set_num_threads(2);
  c10::InferenceMode guard;
  auto x = torch::randn({8, 64, 120, 120}).contiguous(at::MemoryFormat::ChannelsLast);
  auto w = torch::randn({64, 64, 3, 3}).contiguous(at::MemoryFormat::ChannelsLast);
  if (bf16) {
    x = x.to(torch::kBFloat16);
    w = w.to(torch::kBFloat16);
  }
  for (auto _ : state) {
    auto y = torch::conv2d(x, w, {}, 1, 1);
    benchmark::DoNotOptimize(y.data_ptr());
  }
  const double macs = 8.0 * 64 * 120 * 120 * 64 * 9;
  state.counters["GFLOP/s"] =
      benchmark::Counter(2.0 * macs * state.iterations() / 1e9, benchmark::Counter::kIsRate);
}
void BM_Conv3x3Fp32(benchmark::State& s) { Conv(s, false); }
void BM_Conv3x3Bf16(benchmark::State& s) { Conv(s, true); }
BENCHMARK(BM_Conv3x3Fp32)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Conv3x3Bf16)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
