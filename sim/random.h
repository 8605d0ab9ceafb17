#pragma once

#include <cstdint>

namespace ems::sim {

// A small seeded generator with a fixed algorithm (SplitMix64), so layouts and noise are
// the same on every standard library, unlike std::uniform_real_distribution.
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}

  uint64_t Next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double Uniform01() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double low, double high) { return low + (high - low) * Uniform01(); }
  // Standard normal (Box-Muller on two uniforms).
  double Normal();

 private:
  uint64_t state_;
};

}  // namespace ems::sim
