// A deterministic random stream: xoshiro256** seeded through SplitMix64, with the few
// distributions the algorithms need implemented here (not with <random>'s distributions, whose
// results differ between standard libraries), so a seed means the same run everywhere.
//
// A Random is a value; copying it copies the stream's position. Not thread-safe: give every
// thread and every purpose its own stream (DeriveSeed).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "common/random/seed.h"

namespace ero {

class Random {
 public:
  explicit Random(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& s : state_) {
      x = SplitMix64(x);
      s = x;
    }
  }

  // 64 uniformly distributed bits.
  std::uint64_t Next() {
    const std::uint64_t result = Rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = Rotl(state_[3], 45);
    return result;
  }

  // Uniform in [0, 1), 53 bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n); n > 0. Lemire's method without bias.
  std::uint64_t Below(std::uint64_t n) {
    std::uint64_t x = Next();
    __uint128_t m = static_cast<__uint128_t>(x) * n;
    auto low = static_cast<std::uint64_t>(m);
    if (low < n) {
      const std::uint64_t threshold = (0 - n) % n;
      while (low < threshold) {
        x = Next();
        m = static_cast<__uint128_t>(x) * n;
        low = static_cast<std::uint64_t>(m);
      }
    }
    return static_cast<std::uint64_t>(m >> 64);
  }
  // Uniform index into a container of `size` > 0 elements.
  int Index(std::size_t size) { return static_cast<int>(Below(size)); }
  // True with probability p.
  bool Chance(double p) { return Uniform() < p; }
  // Normal with the given mean and standard deviation (Box-Muller, one value per call).
  double Normal(double mean, double sd) {
    double u = Uniform();
    while (u <= 0.0) u = Uniform();
    const double v = Uniform();
    return mean + sd * std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * std::numbers::pi * v);
  }

  friend bool operator==(const Random&, const Random&) = default;

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> state_{};
};

}  // namespace ero
