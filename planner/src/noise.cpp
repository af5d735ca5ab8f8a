#include "pace/planner/noise.h"

#include <algorithm>
#include <cmath>

#include "pace/core/config.h"

namespace pace::planner {

double NoiseConfig::VarianceV() const {
  return std_v * std_v * std::exp(2.0 * lognormal_sigma * lognormal_sigma);
}
double NoiseConfig::VarianceOmega() const {
  return std_omega * std_omega * std::exp(2.0 * lognormal_sigma * lognormal_sigma);
}

Status NoiseConfig::Validate(const std::string& prefix) const {
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".std_v", std_v));
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".std_omega", std_omega));
  // exp(l * m) with m up to ~5.6 (the 24-bit Box-Muller tail) must stay finite in float.
  PACE_RETURN_IF_ERROR(CheckInRange(prefix + ".lognormal_sigma", lognormal_sigma, 0.0, 3.0));
  return Status::Ok();
}

NormalLogNormalNoise::NormalLogNormalNoise(const NoiseConfig& config, uint64_t seed)
    : config_(config), seed_(seed) {}

namespace {
constexpr int kChunk = 64;  // rollouts per inner block: fixed-size arrays on the stack, no allocation
using Chunk = Eigen::Array<float, kChunk, 1>;

// Uniform in (0, 1) from the top 24 bits: never 0, so log() is finite.
inline float ToUniform(uint32_t h) { return (static_cast<float>(h >> 8) + 0.5f) * (1.0f / 16777216.0f); }
}  // namespace

void NormalLogNormalNoise::Sample(uint64_t iteration, int k0, int k1, Eigen::ArrayXXf& dv,
                                  Eigen::ArrayXXf& domega) const {
  const uint32_t rows = static_cast<uint32_t>(dv.rows());
  const Eigen::Index steps = dv.cols();
  // Two keys from (seed, iteration): round one offsets the counter, round two decorrelates iterations
  // whose counter windows would otherwise overlap.
  const uint32_t key1 = LowBias32(static_cast<uint32_t>(seed_) ^ LowBias32(static_cast<uint32_t>(seed_ >> 32) + 0x9e3779b9U));
  const uint32_t key2 = LowBias32(key1 ^ LowBias32(static_cast<uint32_t>(iteration) + 0x632be5abU) ^
                                  LowBias32(static_cast<uint32_t>(iteration >> 32) + 0x85ebca6bU));
  const float sv = static_cast<float>(config_.std_v);
  const float sw = static_cast<float>(config_.std_omega);
  const float ls = static_cast<float>(config_.lognormal_sigma);
  constexpr float kTwoPi = 6.28318530717958647692f;
  alignas(64) uint32_t h[4][kChunk];
  Chunk u1, u2, u3, u4, r1, r2;
  for (Eigen::Index t = 0; t < steps; ++t) {
    for (int kb = k0; kb < k1; kb += kChunk) {
      const int n = std::min(kChunk, k1 - kb);
      // Counter of (t, k, j): 4 * (t * rows + k) + j; the layout is fixed by the batch size.
      const uint32_t base = 4U * (static_cast<uint32_t>(t) * rows + static_cast<uint32_t>(kb));
      for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < kChunk; ++i) {
          h[j][i] = LowBias32(LowBias32(base + 4U * static_cast<uint32_t>(i) + static_cast<uint32_t>(j) + key1) ^ key2);
        }
      }
      for (int i = 0; i < kChunk; ++i) {
        u1[i] = ToUniform(h[0][i]);
        u2[i] = ToUniform(h[1][i]);
        u3[i] = ToUniform(h[2][i]);
        u4[i] = ToUniform(h[3][i]);
      }
      // Box-Muller: (u1, u2) -> the two Gaussians n of (v, omega); (u3, u4) -> the two m of the
      // log-normal multipliers.
      r1 = (-2.0f * u1.log()).sqrt();
      r2 = (-2.0f * u3.log()).sqrt();
      u2 *= kTwoPi;
      u4 *= kTwoPi;
      // du_v = std_v * n_v * exp(ls * m_v), du_w = std_w * n_w * exp(ls * m_w).
      const Chunk nlv = sv * r1 * u2.cos() * (ls * r2 * u4.cos()).exp();
      const Chunk nlw = sw * r1 * u2.sin() * (ls * r2 * u4.sin()).exp();
      dv.col(t).segment(kb, n) = nlv.head(n);
      domega.col(t).segment(kb, n) = nlw.head(n);
    }
  }
}

}  // namespace pace::planner
