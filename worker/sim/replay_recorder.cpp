#include "worker/sim/replay_recorder.h"

#include <algorithm>
#include <cassert>

#include <Eigen/Geometry>

#include "common/math/obb.h"

namespace ero {
namespace {

void SetVec3(const Eigen::Vector3d& v, v1::Vec3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

}  // namespace

ReplayRecorder::ReplayRecorder(int steps_per_frame)
    : steps_per_frame_(std::max(1, steps_per_frame)) {}

void ReplayRecorder::Start(const Simulation& simulation) {
  started_ = true;
  committed_step_ = pending_step_ = -1;
  replay_.Clear();
  replay_.set_version(1);
  const EvaluationOptions& options = simulation.options();
  const Environment& environment = options.environment;
  replay_.set_environment(environment.name);
  replay_.set_floor(environment.floor);
  for (const OrientedBox& wall : EnvironmentBoxes(environment)) {
    v1::ReplayBox* box = replay_.add_scenery();
    SetVec3(wall.centre, box->mutable_centre());
    SetVec3(2.0 * wall.half_extents, box->mutable_size());
    const Eigen::Quaterniond q(wall.axes);
    for (double c : {q.w(), q.x(), q.y(), q.z()}) box->add_rotation(c);
  }
  if (environment.barrier) SetVec3(environment.barrier->target(), replay_.mutable_target());
  replay_.set_seconds_per_step(1.0 / options.physics.steps_per_second);
  replay_.set_steps_per_frame(steps_per_frame_);

  // The boxes, numbering the copies of each genome node in construction order.
  const Phenotype& phenotype = simulation.phenotype();
  std::vector<int> copies;
  for (const PhenotypePart& p : phenotype.parts) {
    if (p.node >= static_cast<int>(copies.size())) copies.resize(p.node + 1, 0);
    v1::ReplayPart* part = replay_.add_parts();
    part->set_node(p.node);
    part->set_copy(copies[p.node]++);
    part->set_parent(p.parent);
    part->set_connection(p.connection);
    if (p.parent >= 0) part->set_joint(std::string(JointTypeName(p.joint)));
    SetVec3(2.0 * p.half_extents, part->mutable_size());
    part->set_mirrored(p.mirrored());
    part->set_depth(p.depth);
  }
  pending_poses_.assign(7 * phenotype.parts.size(), 0.0f);
}

void ReplayRecorder::Commit() {
  if (pending_step_ < 0 || pending_step_ == committed_step_) return;
  replay_.add_time(pending_time_);
  for (float v : pending_poses_) replay_.add_poses(v);
  for (float v : pending_com_) replay_.add_centre_of_mass(v);
  committed_step_ = pending_step_;
}

void ReplayRecorder::OnStep(const Simulation& simulation) {
  if (!started_ || simulation.steps() == 0) Start(simulation);
  // The evaluation shows the state after a watchdog stop once more: nothing new then.
  if (simulation.steps() == pending_step_) return;
  pending_step_ = simulation.steps();
  pending_time_ = static_cast<float>(simulation.time());
  for (int i = 0; i < simulation.part_count(); ++i) {
    const PartPose pose = simulation.pose(i);
    float* out = &pending_poses_[7 * static_cast<std::size_t>(i)];
    out[0] = static_cast<float>(pose.position.x());
    out[1] = static_cast<float>(pose.position.y());
    out[2] = static_cast<float>(pose.position.z());
    out[3] = static_cast<float>(pose.orientation.w());
    out[4] = static_cast<float>(pose.orientation.x());
    out[5] = static_cast<float>(pose.orientation.y());
    out[6] = static_cast<float>(pose.orientation.z());
  }
  const Eigen::Vector3d com = simulation.CentreOfMass();
  for (int a = 0; a < 3; ++a) pending_com_[a] = static_cast<float>(com[a]);
  if (pending_step_ % steps_per_frame_ == 0) Commit();
}

v1::Replay ReplayRecorder::Finish(const EvaluationResult& result, const std::string& title) {
  if (!started_) {
    replay_.Clear();
    replay_.set_version(1);
    replay_.set_steps_per_frame(steps_per_frame_);
  }
  Commit();  // the last step is always a frame
  replay_.set_title(title);
  *replay_.mutable_result() = ToProto(result);
  v1::Replay out = std::move(replay_);
  replay_.Clear();
  started_ = false;
  committed_step_ = pending_step_ = -1;
  return out;
}

v1::Replay RecordTest(const Genome& genome, const EvaluationOptions& options, EvaluationSeed seed,
                      int steps_per_frame, const std::string& title, EvaluationResult* result) {
  ReplayRecorder recorder(steps_per_frame);
  const EvaluationResult evaluated = Evaluate(genome, options, seed, &recorder);
  v1::Replay replay = recorder.Finish(evaluated, title);
  replay.set_environment(options.environment.name);  // also for an invalid, unsimulated one
  if (result) *result = evaluated;
  return replay;
}

}  // namespace ero
