// Shared by pace-load's modes: the synthetic Level-1 inputs, the percentile of a sample and the --target
// list.
#pragma once

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "pace/core/grid.h"
#include "pace/core/text.h"

namespace pace::load {

// A corridor with a side opening, its length varied by `seed` so callers' inputs differ.
inline OccupancyGrid SyntheticLevel1(int seed) {
  OccupancyGrid g = OccupancyGrid::Filled(240, 240, 0.1f, kUnknown);
  std::mt19937 rng(static_cast<unsigned>(seed));
  const int len = 40 + static_cast<int>(rng() % 40);
  for (int r = 112; r < 128; ++r) {
    for (int c = 100; c < 120 + len; ++c) g.Set(r, c, kFree);
  }
  for (int c = 100; c < 120 + len; ++c) {
    g.Set(111, c, kOccupied);
    g.Set(128, c, kOccupied);
  }
  return g;
}

// Nearest-rank percentile p in [0, 100]; 0 for an empty sample.
inline double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p / 100.0 * (v.size() - 1) + 0.5));
  return v[i];
}

// The servers of --target, a comma-separated list (several replicas: robot i connects to i mod n), empty
// entries dropped. Empty when there are none.
inline std::vector<std::string> Targets(const std::string& target) {
  std::vector<std::string> out;
  for (std::string& t : SplitFields(target, ',')) {
    if (!t.empty()) out.push_back(std::move(t));
  }
  return out;
}

}  // namespace pace::load
