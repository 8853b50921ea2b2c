#include "sim/evaluation_proto.h"

#include "genome/genome_proto.h"

namespace ero {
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
  return out;
}

}  // namespace ero
