// pace/sim/random.h — portable, seedable random streams.
//
// The standard library's distributions are implementation-defined, so the dataset would differ between
// standard libraries. Every random number in pace::sim comes from this SplitMix64 generator and the two
// distributions below, and every stream is derived from (seed, world id, sample index) with StreamSeed(),
// never from thread scheduling. Same seed, same bytes.
//
//   pace::sim::Rng rng(pace::sim::StreamSeed(seed, world_id, sample_index));
//   double u = rng.Uniform();        // [0, 1)
//   double g = rng.Normal(0.0, 0.2);
//
// Threading: one Rng per thread / stream.
#pragma once

#include <cmath>
#include <cstdint>

namespace pace::sim {

// SplitMix64 (Steele, Lea, Flood 2014) finaliser.
inline uint64_t Mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Independent stream id for (seed, a, b, c), e.g. (seed, world id, sample index, purpose).
inline uint64_t StreamSeed(uint64_t seed, uint64_t a, uint64_t b = 0, uint64_t c = 0) {
  return Mix64(Mix64(Mix64(Mix64(seed) ^ a) ^ b) ^ c);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    state_ += 0x9E3779B97F4A7C15ull;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n).
  uint64_t Below(uint64_t n) { return n == 0 ? 0 : Next() % n; }
  // Box-Muller; one value per call (the pair's second half is dropped to keep streams simple).
  double Normal(double mean, double stddev) {
    double u1 = Uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    const double u2 = Uniform();
    return mean + stddev * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  uint64_t state_;
};

}  // namespace pace::sim
