// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// A small deterministic random source for simulation: xoshiro256** seeded by splitmix64,
/// normal deviates by the polar method. The same seed gives the same stream on every
/// platform and standard library (std::normal_distribution does not). No allocation.

#include <cmath>
#include <cstdint>

namespace parakin::sim {

/// A seeded pseudo-random stream (random.hpp). Copying it copies the stream's state.
class Random {
 public:
  /// The stream of `seed` (any value, 0 included).
  explicit Random(std::uint64_t seed = 1) {
    for (std::uint64_t& s : state_) {
      seed += 0x9E3779B97F4A7C15ull;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      s = z ^ (z >> 31);
    }
  }

  /// The next 64 uniformly random bits.
  std::uint64_t next() noexcept {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9, t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }
  /// Uniform on [0, 1).
  double uniform() noexcept { return double(next() >> 11) * 0x1.0p-53; }
  /// Uniform on [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Standard normal.
  double normal() noexcept {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2 * uniform() - 1;
      v = 2 * uniform() - 1;
      s = u * u + v * v;
    } while (s >= 1 || s == 0);
    const double f = std::sqrt(-2 * std::log(s) / s);
    spare_ = v * f;
    have_spare_ = true;
    return u * f;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t state_[4]{};
  double spare_ = 0;
  bool have_spare_ = false;
};

}  // namespace parakin::sim
