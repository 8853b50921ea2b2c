#include "sim/watchdog.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>


namespace ero {

std::string_view StopReasonName(StopReason reason) {
  switch (reason) {
    case StopReason::kFinished:
      return "finished";
    case StopReason::kInvalid:
      return "invalid";
    case StopReason::kSeparation:
      return "separation";
    case StopReason::kLinearSpeed:
      return "linear-speed";
    case StopReason::kAngularSpeed:
      return "angular-speed";
    case StopReason::kOscillation:
      return "oscillation";
    case StopReason::kNotFinite:
      return "not-finite";
  }
  return "?";
}

Watchdog::Watchdog(const WatchdogOptions& options, int parts)
    : options_(options),
      window_mask_(options.oscillation_window >= 64
                       ? ~std::uint64_t{0}
                       : (std::uint64_t{1} << std::max(1, options.oscillation_window)) - 1),
      previous_velocity_(parts, Eigen::Vector3d::Zero()),
      reversals_(parts, 0) {}

std::optional<Stop> Watchdog::Check(std::span<const PartKinematics> parts,
                                    std::span<const JointGap> joints) {
  const double max_v2 = options_.max_linear_speed * options_.max_linear_speed;
  const double max_w2 = options_.max_angular_speed * options_.max_angular_speed;
  const double min_v2 = options_.oscillation_min_speed * options_.oscillation_min_speed;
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
    // Oscillation: count the steps of the window in which the velocity reversed.
    const Eigen::Vector3d& before = previous_velocity_[i];
    const bool reversed =
        v2 > min_v2 && before.squaredNorm() > min_v2 && p.velocity.dot(before) < 0.0;
    reversals_[i] = ((reversals_[i] << 1) | (reversed ? 1u : 0u)) & window_mask_;
    previous_velocity_[i] = p.velocity;
    const int count = std::popcount(reversals_[i]);
    if (count > options_.max_reversals) {
      return Stop{StopReason::kOscillation,
                  fmt::format("part {} reversed direction {} times in {} steps", i, count,
                                  options_.oscillation_window)};
    }
  }
  for (const JointGap& j : joints) {
    const double gap = (j.on_parent - j.on_child).norm();
    if (!(gap <= options_.max_separation)) {
      return Stop{StopReason::kSeparation,
                  fmt::format("the joint of part {} opened {:.3g} m, above {:.3g}", j.child, gap,
                                  options_.max_separation)};
    }
  }
  return std::nullopt;
}

}  // namespace ero
