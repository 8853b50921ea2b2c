#include "common/evaluation/evaluation_result.h"

#include "common/genome/genome_proto.h"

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
    case StopReason::kFailed:
      return "failed";
  }
  return "?";
}

v1::StopReason ToProto(StopReason reason) {
  // The proto enum lists the reasons in the same order, after UNSPECIFIED.
  return static_cast<v1::StopReason>(static_cast<int>(reason) + 1);
}

v1::EvaluationResult ToProto(const EvaluationResult& result) {
  v1::EvaluationResult out;
  out.set_fitness(result.fitness);
  out.set_stop_reason(ToProto(result.stop_reason));
  out.set_stop_detail(result.stop_detail);
  *out.mutable_start_centre() = ToProto(result.start_centre);
  *out.mutable_final_centre() = ToProto(result.final_centre);
  out.set_steps(result.steps);
  out.set_max_steps(result.max_steps);
  out.set_parts(result.parts);
  out.set_volume(result.volume);
  for (const Eigen::Vector3d& size : result.learned_sizes) *out.add_learned_sizes() = ToProto(size);
  out.set_simulated_steps(result.simulated_steps);
  out.set_reflection(result.reflection);
  out.set_recursion(result.recursion);
  out.set_driven_joints(result.driven_joints);
  out.set_max_turn(result.max_turn);
  out.set_wave_joints(result.wave_joints);
  out.set_max_gap(result.max_gap);
  return out;
}

EvaluationResult FromProto(const v1::EvaluationResult& proto) {
  EvaluationResult out;
  out.fitness = proto.fitness();
  const int reason = static_cast<int>(proto.stop_reason()) - 1;
  out.stop_reason = reason >= 0 && reason <= static_cast<int>(StopReason::kFailed)
                        ? static_cast<StopReason>(reason)
                        : StopReason::kFinished;
  out.stop_detail = proto.stop_detail();
  out.start_centre = FromProto(proto.start_centre());
  out.final_centre = FromProto(proto.final_centre());
  out.steps = proto.steps();
  out.max_steps = proto.max_steps();
  out.parts = proto.parts();
  out.volume = proto.volume();
  for (const v1::Vec3& size : proto.learned_sizes()) out.learned_sizes.push_back(FromProto(size));
  out.simulated_steps = proto.simulated_steps();
  out.reflection = proto.reflection();
  out.recursion = proto.recursion();
  out.driven_joints = proto.driven_joints();
  out.max_turn = proto.max_turn();
  out.wave_joints = proto.wave_joints();
  out.max_gap = proto.max_gap();
  return out;
}

}  // namespace ero
