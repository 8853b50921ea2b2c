// What one fitness evaluation produced (thesis 2.2.4) and why a run stopped: plain values shared
// by the simulation that makes them, the project that combines them and the wire/JSON form
// (ero.v1.EvaluationResult).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "ero/v1/evaluation.pb.h"

namespace ero {

enum class StopReason : std::uint8_t {
  kFinished,      // ran for the whole test
  kInvalid,       // failed the validity test (2.2.5); never simulated
  kSeparation,    // a joint's anchors drifted apart
  kLinearSpeed,   // a part moved too fast
  kAngularSpeed,  // a part spun too fast
  kOscillation,   // a part oscillated unrealistically fast
  kNotFinite,     // NaN or infinity in the state
  kFailed,        // never evaluated: every attempt crashed or timed out (a poison task)
};
std::string_view StopReasonName(StopReason reason);

// A rotor: a joint DOF that turned one way by more than a whole turn (EvaluationResult::max_turn).
inline constexpr double kRotorTurn = 6.283185307179586;
// An undulating swimmer: a travelling wave along at least this many joints (wave_joints).
inline constexpr int kUndulatingJoints = 2;

struct EvaluationResult {
  double fitness = 0.0;  // zero when invalid or stopped by the watchdog
  StopReason stop_reason = StopReason::kFinished;
  std::string stop_detail;
  Eigen::Vector3d start_centre = Eigen::Vector3d::Zero();  // centre of mass at the start
  Eigen::Vector3d final_centre = Eigen::Vector3d::Zero();  // ... at the end (the behaviour, 4.1)
  int steps = 0;      // steps simulated
  int max_steps = 0;  // steps of the full test
  int parts = 0;      // phenotype parts
  double volume = 0.0;  // total phenotype volume, m^3
  // The body and how it moved (docs/data.md): a mirrored copy made by a reflection flag; a
  // genome node copied more than once (mirrored copies not counted); joints an effector drove;
  // the largest one-way turn of any joint DOF, rad (a rotor above 2 pi); joints in the longest
  // chain carrying a travelling wave (0: none); the widest joint gap at any step, m.
  bool reflection = false;
  bool recursion = false;
  int driven_joints = 0;
  double max_turn = 0.0;
  int wave_joints = 0;
  double max_gap = 0.0;
  // Lifetime learning (3.2): the block size of every genome node the final test used (empty
  // without learning), and every step simulated, learning included.
  std::vector<Eigen::Vector3d> learned_sizes;
  long simulated_steps = 0;
};

// The wire/JSON form and back.
v1::EvaluationResult ToProto(const EvaluationResult& result);
v1::StopReason ToProto(StopReason reason);
EvaluationResult FromProto(const v1::EvaluationResult& proto);

}  // namespace ero
