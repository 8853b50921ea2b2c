// The joint effector transformation of 2.2.2: clip to [-1, 1], then average the last `window`
// clipped values (the mass scale is a constant factor the simulation applies).
#pragma once

#include <algorithm>
#include <array>

#include "common/evaluation/evaluation_options.h"

namespace ero {

class EffectorFilter {
 public:
  static constexpr int kMaxWindow = kMaxEffectorWindow;

  // `window` in [1, kMaxWindow]; the history starts at zero so torques ramp up gently.
  explicit EffectorFilter(int window = 10) : window_(std::clamp(window, 1, kMaxWindow)) {}

  // Adds one effector value and returns the mean of the last `window` clipped values.
  double Push(double value) {
    const double clipped = std::clamp(value, -1.0, 1.0);
    sum_ += clipped - history_[next_];
    history_[next_] = clipped;
    next_ = (next_ + 1) % window_;
    // Recompute the sum once per cycle so rounding cannot drift over long runs.
    if (next_ == 0) {
      sum_ = 0.0;
      for (int i = 0; i < window_; ++i) sum_ += history_[i];
    }
    return sum_ / window_;
  }

 private:
  int window_;
  int next_ = 0;
  double sum_ = 0.0;
  std::array<double, kMaxWindow> history_{};
};

}  // namespace ero
