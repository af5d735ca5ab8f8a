// What a forecast request costs at the edge before any model runs: decoding and validating the Level-1
// grid (57 600 cells) and encoding the Level-2 answer.
#include <benchmark/benchmark.h>

#include <random>

#include "pace/proto/convert.h"

namespace {

pace::v1::OccupancyGrid StandardGridMessage() {
  pace::OccupancyGrid g = pace::OccupancyGrid::Filled(240, 240, 0.1f, pace::kUnknown);
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> v(-1, 1);
  for (auto& c : g.mutable_cells()) c = static_cast<int8_t>(v(rng));
  pace::v1::OccupancyGrid msg;
  pace::proto::GridToProto(g, &msg);
  return msg;
}

void BM_GridFromProto(benchmark::State& state) {
  const pace::v1::OccupancyGrid msg = StandardGridMessage();
  for (auto _ : state) {
    auto g = pace::proto::GridFromProto(msg);
    benchmark::DoNotOptimize(g);
  }
  state.SetBytesProcessed(state.iterations() * msg.cells().size());
}
BENCHMARK(BM_GridFromProto);

void BM_GridToProto(benchmark::State& state) {
  auto g = pace::proto::GridFromProto(StandardGridMessage());
  pace::v1::OccupancyGrid msg;
  for (auto _ : state) {
    pace::proto::GridToProto(*g, &msg);
    benchmark::DoNotOptimize(msg);
  }
  state.SetBytesProcessed(state.iterations() * g->cells().size());
}
BENCHMARK(BM_GridToProto);

}  // namespace
