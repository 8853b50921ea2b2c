#include "worker/sim/watchdog.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>


namespace ero {

Watchdog::Watchdog(const WatchdogOptions& options, int parts)
    : options_(options),
      window_mask_(options.oscillation_window >= 64
                       ? ~std::uint64_t{0}
                       : (std::uint64_t{1} << std::max(1, options.oscillation_window)) - 1),
      previous_velocity_(parts, Eigen::Vector3d::Zero()),
      previous_spin_(parts, Eigen::Vector3d::Zero()),
      reversals_(parts, 0),
      spin_reversals_(parts, 0) {}

namespace {

// Shifts one step into a part's reversal register: a reversal is a velocity pointing against the
// previous step's, both above `min2` (squared). Returns the reversals in the window.
int Reversals(const Eigen::Vector3d& now, Eigen::Vector3d& before, double min2,
              std::uint64_t mask, std::uint64_t& bits) {
  const bool reversed = now.squaredNorm() > min2 && before.squaredNorm() > min2 && now.dot(before) < 0.0;
  bits = ((bits << 1) | (reversed ? 1u : 0u)) & mask;
  before = now;
  return std::popcount(bits);
}

}  // namespace

std::optional<Stop> Watchdog::Check(std::span<const PartKinematics> parts,
                                    std::span<const JointGap> joints) {
  const double max_v2 = options_.max_linear_speed * options_.max_linear_speed;
  const double max_w2 = options_.max_angular_speed * options_.max_angular_speed;
  const double min_v2 = options_.oscillation_min_speed * options_.oscillation_min_speed;
  const double min_w2 = options_.oscillation_min_spin * options_.oscillation_min_spin;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const PartKinematics& p = parts[i];
    if (!p.position.allFinite() || !p.velocity.allFinite() || !p.angular_velocity.allFinite()) {
      return Stop{StopReason::kNotFinite, fmt::format("part {} has a non-finite state", i)};
    }
    const double v2 = p.velocity.squaredNorm();
    if (v2 > max_v2) {
      return Stop{StopReason::kLinearSpeed,
                  fmt::format("part {} moves at {:.3g} m/s, above {:.3g}", i, std::sqrt(v2),
                                  options_.max_linear_speed)};
    }
    const double w2 = p.angular_velocity.squaredNorm();
    if (w2 > max_w2) {
      return Stop{StopReason::kAngularSpeed,
                  fmt::format("part {} spins at {:.3g} rad/s, above {:.3g}", i, std::sqrt(w2),
                                  options_.max_angular_speed)};
    }
    // Oscillation: count the steps of the window in which the velocity or spin reversed.
    const int moves = Reversals(p.velocity, previous_velocity_[i], min_v2, window_mask_,
                                reversals_[i]);
    const int turns = Reversals(p.angular_velocity, previous_spin_[i], min_w2, window_mask_,
                                spin_reversals_[i]);
    if (moves > options_.max_reversals || turns > options_.max_reversals) {
      return Stop{StopReason::kOscillation,
                  fmt::format("part {} reversed its {} {} times in {} steps", i,
                              moves > options_.max_reversals ? "direction" : "spin",
                              std::max(moves, turns), options_.oscillation_window)};
    }
  }
  widest_gap_ = 0.0;
  for (const JointGap& j : joints) {
    const double gap = (j.on_parent - j.on_child).norm();
    widest_gap_ = std::max(widest_gap_, gap);
    if (!(gap <= options_.max_separation)) {
      return Stop{StopReason::kSeparation,
                  fmt::format("the joint of part {} opened {:.3g} m, above {:.3g}", j.child, gap,
                                  options_.max_separation)};
    }
  }
  return std::nullopt;
}

}  // namespace ero
