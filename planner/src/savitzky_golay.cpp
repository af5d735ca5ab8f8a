#include "pace/planner/savitzky_golay.h"

#include <algorithm>
#include <string>

#include <Eigen/QR>

namespace pace::planner {

StatusOr<SavitzkyGolay> SavitzkyGolay::Create(int window, int order) {
  if (window < 3 || window % 2 == 0 || window > 201) {
    return InvalidArgumentError("savitzky_golay.window = " + std::to_string(window) +
                                " must be odd and in 3..201");
  }
  if (order < 0 || order >= window) {
    return InvalidArgumentError("savitzky_golay.order = " + std::to_string(order) + " must be in 0.." +
                                std::to_string(window - 1));
  }
  // Vandermonde A (window x order+1) on positions -m..m. The least-squares coefficients are
  // a = pinv(A) y, and the fitted value at position p is [1 p p^2 ...] a; stacking those rows gives
  // W = A pinv(A), the hat matrix. Row j of W is the set of weights for output position j.
  const int m = window / 2;
  Eigen::MatrixXd a(window, order + 1);
  for (int i = 0; i < window; ++i) {
    double p = 1.0;
    for (int j = 0; j <= order; ++j) {
      a(i, j) = p;
      p *= static_cast<double>(i - m);
    }
  }
  const Eigen::MatrixXd pinv = a.colPivHouseholderQr().solve(Eigen::MatrixXd::Identity(window, window));
  SavitzkyGolay sg;
  sg.window_ = window;
  sg.order_ = order;
  sg.weights_ = a * pinv;
  sg.weights_t_ = sg.weights_.transpose().cast<float>();
  return sg;
}

void SavitzkyGolay::Apply(const float* in, float* out, int n) const {
  if (n < window_) {
    std::copy(in, in + n, out);
    return;
  }
  const int m = window_ / 2;
  const auto window = [&](int start) { return Eigen::Map<const Eigen::VectorXf>(in + start, window_); };
  for (int i = 0; i < m; ++i) out[i] = weights_t_.col(i).dot(window(0));
  const auto centre = weights_t_.col(m);
  for (int i = m; i < n - m; ++i) out[i] = centre.dot(window(i - m));
  for (int i = n - m; i < n; ++i) out[i] = weights_t_.col(window_ - (n - i)).dot(window(n - window_));
}

}  // namespace pace::planner
