// pace/planner/savitzky_golay.h — Savitzky-Golay smoothing of a control channel.
//
// Savitzky & Golay (1964): each output sample is the value at that sample of the least-squares polynomial
// of degree `order` fitted to the `window` samples around it. Interior samples use the centred window; the
// first and last half-window samples use the first / last full window, evaluated at their own offset
// (the "edge fit" of Gorry 1990), so no padding value has to be invented. All weights are computed once,
// in Create(); Apply() is a fixed small matrix-vector product per sample, allocation-free.
//
//   auto sg = pace::planner::SavitzkyGolay::Create(/*window=*/9, /*order=*/2);
//   sg->Apply(in.data(), out.data(), 100);       // in and out must not alias
//
// Threading: immutable after Create(); Apply is const.
#pragma once

#include <Eigen/Core>

#include "pace/core/status.h"

namespace pace::planner {

class SavitzkyGolay {
 public:
  SavitzkyGolay() = default;
  // window odd, >= 3 and > order; order >= 0.
  static StatusOr<SavitzkyGolay> Create(int window, int order);

  int window() const { return window_; }
  int order() const { return order_; }
  // Row j: weights over the window's samples for the fitted value at window position j (0..window-1);
  // row window/2 is the classic centred coefficient set.
  const Eigen::MatrixXd& weights() const { return weights_; }

  // Smooths n samples (n >= window; shorter inputs are copied unchanged). in and out must not alias.
  void Apply(const float* in, float* out, int n) const;

 private:
  int window_ = 0;
  int order_ = 0;
  Eigen::MatrixXd weights_;
  Eigen::MatrixXf weights_t_;  // weights_ transposed, float: column j = output position j
};

}  // namespace pace::planner
