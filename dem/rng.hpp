// A small, fully specified generator (SplitMix64, Steele, Lea & Flood, OOPSLA 2014), so a seed
// gives the same insertion sequence on every platform and standard library.
#pragma once

#include <cstdint>

namespace granflow {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // The whole state, for checkpoints.
  std::uint64_t& state() { return state_; }

 private:
  std::uint64_t state_;
};

}  // namespace granflow
