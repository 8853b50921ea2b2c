// How a creature moved its joints over a test: which joints its effectors drove, how far each
// joint turned one way (a rotor turns on; a stroke between stops does not), how wide its joints
// opened, and whether a travelling wave ran along a chain of joints (an undulating swimmer,
// thesis 3.4's "snake-like creature swimming in a sinusoidal pattern"). docs/data.md defines
// each measure.
//
// A GaitTracker is fed by the simulation once per step; everything it keeps is allocated by
// Reserve before the first step. Pure: no ODE, no I/O. Not thread-safe.
#pragma once

#include <array>
#include <vector>

#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome.h"

namespace ero {

// What GaitTracker::Summary reports.
struct Gait {
  int driven_joints = 0;    // joints whose effectors applied a torque at some step
  double max_turn = 0.0;    // largest range of one DOF's unwrapped angle over the test, rad
  int wave_joints = 0;      // joints in the longest chain carrying a travelling wave (0: none)
  double max_gap = 0.0;     // widest joint gap at any step, m
};

class GaitTracker {
 public:
  // Angles are sampled every `sample_steps` steps for the wave analysis (15 Hz at 60 steps a
  // second); the first `settle_seconds` of a test are left out of it.
  static constexpr int kSampleSteps = 4;
  static constexpr double kSettleSeconds = 5.0;

  // One entry per part: its parent (-1 for the root) and its joint's degrees of freedom.
  GaitTracker(std::vector<int> parents, std::vector<int> dofs);

  // Room for a test of `steps` steps, so that no step allocates.
  void Reserve(int steps);

  // The angle of `part`'s DOF `dof` as its sensor read it this step (radians, in (-pi, pi]
  // for the ones that wrap); then NextStep once every angle of the step is in.
  void OnAngle(int part, int dof, double angle);
  void NextStep();
  // A torque applied to `part`'s joint this step, as a share of its torque at effector value 1.
  void OnTorque(int part, double share);
  // The widest joint gap after a step, m.
  void OnGap(double gap) { max_gap_ = gap > max_gap_ ? gap : max_gap_; }

  // The measures of the test so far; `steps_per_second` dates the samples.
  Gait Summary(int steps_per_second) const;

 private:
  struct Dof {
    int part = 0;
    int dof = 0;
    double last = 0.0;       // the angle as last read, in (-pi, pi]
    double unwrapped = 0.0;  // the angle with whole turns counted
    double low = 0.0, high = 0.0;
    std::vector<float> samples;  // the unwrapped angle every kSampleSteps steps
  };
  std::vector<int> parents_;
  std::vector<int> first_dof_;  // per part: index of its first Dof in dofs_ (dofs_.size() if none)
  std::vector<int> dof_count_;
  std::vector<Dof> dofs_;
  std::vector<bool> driven_;    // per part
  double max_gap_ = 0.0;
  int step_ = 0;
};

// The travelling-wave analysis alone, for tests: `samples[j]` is joint j's main angle sampled
// every `dt` seconds, `parents[j]` the joint it hangs from (-1: none, at the root). Returns the
// number of joints in the longest chain whose neighbours oscillate at one frequency with a lag
// between 30 and 150 degrees, the same way round all along (0 when no two do).
int TravellingWaveJoints(const std::vector<std::vector<float>>& samples,
                         const std::vector<int>& parents, double dt);

}  // namespace ero
