#include "pace/planner/noise.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pace::planner {
namespace {

struct Moments {
  double mean = 0.0, var = 0.0, fourth = 0.0;  // mean, variance, fourth central moment
};
Moments Measure(const Eigen::ArrayXXf& a) {
  Moments m;
  const double n = static_cast<double>(a.size());
  m.mean = a.cast<double>().sum() / n;
  const Eigen::ArrayXXd c = a.cast<double>() - m.mean;
  m.var = c.square().sum() / n;
  m.fourth = c.square().square().sum() / n;
  return m;
}

// Tolerances are 5 standard errors of the estimators, from the closed-form moments:
//   SE(mean) = sqrt(Var / n),  SE(var) = sqrt((E[du^4] - Var^2) / n),
// with du = s n l: Var = s^2 exp(2 sl^2), E[du^4] = 3 s^4 exp(8 sl^2) (E[n^4] = 3, E[l^4] = exp(8 sl^2)).
void CheckAgainstClosedForm(const NoiseConfig& cfg) {
  const int k = 1024, steps = 1000;  // ~1e6 samples per channel
  Eigen::ArrayXXf dv(k, steps), dw(k, steps);
  NormalLogNormalNoise noise(cfg, 42);
  noise.Sample(3, 0, k, dv, dw);
  const double n = static_cast<double>(k) * steps;
  const double sl2 = cfg.lognormal_sigma * cfg.lognormal_sigma;
  for (int ch = 0; ch < 2; ++ch) {
    const double s = ch == 0 ? cfg.std_v : cfg.std_omega;
    const double var = ch == 0 ? cfg.VarianceV() : cfg.VarianceOmega();
    EXPECT_NEAR(var, s * s * std::exp(2.0 * sl2), 1e-12);
    const double fourth = 3.0 * s * s * s * s * std::exp(8.0 * sl2);
    const Moments m = Measure(ch == 0 ? dv : dw);
    EXPECT_NEAR(m.mean, 0.0, 5.0 * std::sqrt(var / n)) << "channel " << ch;
    EXPECT_NEAR(m.var, var, 5.0 * std::sqrt((fourth - var * var) / n)) << "channel " << ch;
  }
}

TEST(NoiseTest, NormalLogNormalMeanAndVarianceMatchTheClosedForm) {
  // Paper std [0.5, 0.1], sigma_LN 1: Var = [0.25 e^2, 0.01 e^2] = [1.847, 0.0739].
  CheckAgainstClosedForm(NoiseConfig{});
}

TEST(NoiseTest, SmallerLogNormalSigma) {
  NoiseConfig cfg;
  cfg.lognormal_sigma = 0.5;  // Var = std^2 e^0.5
  CheckAgainstClosedForm(cfg);
}

TEST(NoiseTest, ZeroLogNormalSigmaIsGaussian) {
  // sigma_LN = 0: du = std * n exactly. A Gaussian has kurtosis 3 (SE sqrt(96 / n) = 0.01 at n = 1e6)
  // and 68.27 % of its mass within one std (binomial SE 0.00047).
  NoiseConfig cfg;
  cfg.lognormal_sigma = 0.0;
  CheckAgainstClosedForm(cfg);
  Eigen::ArrayXXf dv(1024, 1000), dw(1024, 1000);
  NormalLogNormalNoise(cfg, 9).Sample(0, 0, 1024, dv, dw);
  const Moments m = Measure(dv);
  EXPECT_NEAR(m.fourth / (m.var * m.var), 3.0, 0.05);
  const double inside = static_cast<double>((dv.abs() < 0.5f).count()) / dv.size();
  EXPECT_NEAR(inside, 0.682689, 0.0025);
}

TEST(NoiseTest, ChannelsAreUncorrelated) {
  // Independent channels: sample correlation ~ N(0, 1/n), 5 SE = 0.005 at n = 1e6.
  Eigen::ArrayXXf dv(1024, 1000), dw(1024, 1000);
  NormalLogNormalNoise(NoiseConfig{}, 5).Sample(1, 0, 1024, dv, dw);
  const Eigen::ArrayXXd a = dv.cast<double>() - dv.cast<double>().mean();
  const Eigen::ArrayXXd b = dw.cast<double>() - dw.cast<double>().mean();
  const double corr = (a * b).sum() / std::sqrt(a.square().sum() * b.square().sum());
  EXPECT_NEAR(corr, 0.0, 0.005);
}

TEST(NoiseTest, RowsArePureFunctionsOfSeedIterationRowAndStep) {
  const int k = 200, steps = 7;
  NormalLogNormalNoise noise(NoiseConfig{}, 11);
  Eigen::ArrayXXf full_v(k, steps), full_w(k, steps);
  noise.Sample(5, 0, k, full_v, full_w);
  // Any sub-range, aligned or not, reproduces the same rows: what makes threads irrelevant.
  Eigen::ArrayXXf part_v = Eigen::ArrayXXf::Zero(k, steps), part_w = part_v;
  noise.Sample(5, 70, 130, part_v, part_w);
  EXPECT_TRUE((part_v.middleRows(70, 60) == full_v.middleRows(70, 60)).all());
  EXPECT_TRUE((part_w.middleRows(70, 60) == full_w.middleRows(70, 60)).all());
  EXPECT_TRUE((part_v.topRows(70) == 0.0f).all());  // rows outside the range are untouched
  Eigen::ArrayXXf other_v(k, steps), other_w(k, steps);
  noise.Sample(6, 0, k, other_v, other_w);
  EXPECT_FALSE((other_v == full_v).any());  // another iteration: fresh noise everywhere
  NormalLogNormalNoise(NoiseConfig{}, 12).Sample(5, 0, k, other_v, other_w);
  EXPECT_FALSE((other_v == full_v).any());  // another seed too
}

TEST(NoiseTest, ValidateNamesTheField) {
  NoiseConfig cfg;
  cfg.std_v = -0.5;
  EXPECT_EQ(cfg.Validate("planner.noise").message(), "planner.noise.std_v = -0.5 must be >= 0");
  cfg = NoiseConfig{};
  cfg.lognormal_sigma = 4.0;
  EXPECT_NE(cfg.Validate().message().find("lognormal_sigma"), std::string::npos);
}

}  // namespace
}  // namespace pace::planner
