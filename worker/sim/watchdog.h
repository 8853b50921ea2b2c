// The simulation watchdog of thesis 2.2.4: joined parts drifting apart, parts moving or
// spinning too fast, rapid oscillation, and non-finite state each stop a run with zero fitness
// and a stated reason. Pure: it sees kinematics, not ODE. Allocates only when it stops a run.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "common/evaluation/evaluation_options.h"
#include "common/evaluation/evaluation_result.h"

namespace ero {

struct Stop {
  StopReason reason = StopReason::kFinished;
  std::string detail;  // human-readable, naming the part and the value
};

struct PartKinematics {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
};

// A joint's anchor as carried by each of its two parts, in world coordinates.
struct JointGap {
  int child = 0;  // part index of the joint's child
  Eigen::Vector3d on_parent = Eigen::Vector3d::Zero();
  Eigen::Vector3d on_child = Eigen::Vector3d::Zero();
};

class Watchdog {
 public:
  Watchdog(const WatchdogOptions& options, int parts);

  // Checks the state after a step; a Stop when the run must end.
  std::optional<Stop> Check(std::span<const PartKinematics> parts, std::span<const JointGap> joints);
  // The widest joint gap the last Check saw (up to the joint it stopped at), m.
  double widest_gap() const { return widest_gap_; }

 private:
  WatchdogOptions options_;
  std::uint64_t window_mask_;
  // Per part: the last velocities, and one bit per step of the window for each reversal.
  std::vector<Eigen::Vector3d> previous_velocity_;
  std::vector<Eigen::Vector3d> previous_spin_;
  std::vector<std::uint64_t> reversals_;
  std::vector<std::uint64_t> spin_reversals_;
  double widest_gap_ = 0.0;
};

}  // namespace ero
