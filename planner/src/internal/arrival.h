// Shared by the Euclidean and geodesic goal terms: which steps of a row block still pay (cost_terms.h,
// "Arrival").
#pragma once

#include <Eigen/Core>

namespace pace::planner::internal {

// last[i] = the last step of rollout kb + i that pays the goal term: arrival[kb + i], or steps when there
// is no arrival array (every step pays).
inline void LastCostedSteps(const Eigen::ArrayXi* arrival, int steps, int kb, int n, int* last) {
  for (int i = 0; i < n; ++i) last[i] = arrival != nullptr ? (*arrival)[kb + i] : steps;
}

}  // namespace pace::planner::internal
