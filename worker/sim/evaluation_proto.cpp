#include "sim/evaluation_proto.h"

namespace ero {
namespace {

v1::Vec3 ToProtoVec(const Eigen::Vector3d& v) {
  v1::Vec3 out;
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
  return out;
}

}  // namespace

v1::StopReason ToProto(StopReason reason) {
  // The proto enum lists the reasons in the same order, after UNSPECIFIED.
  return static_cast<v1::StopReason>(static_cast<int>(reason) + 1);
}

v1::EvaluationResult ToProto(const EvaluationResult& result) {
  v1::EvaluationResult out;
  out.set_fitness(result.fitness);
  out.set_stop_reason(ToProto(result.stop_reason));
  out.set_stop_detail(result.stop_detail);
  *out.mutable_start_centre() = ToProtoVec(result.start_centre);
  *out.mutable_final_centre() = ToProtoVec(result.final_centre);
  out.set_steps(result.steps);
  out.set_max_steps(result.max_steps);
  out.set_parts(result.parts);
  out.set_volume(result.volume);
  return out;
}

}  // namespace ero
