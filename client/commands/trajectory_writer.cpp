#include "client/commands/trajectory_writer.h"

#include <fmt/format.h>

#include <cstdio>


namespace ero {

TrajectoryWriter::TrajectoryWriter(const std::filesystem::path& path)
    : path_(path), out_(path, std::ios::trunc) {
  if (out_) out_ << "step,time_s,part,x_m,y_m,z_m,qw,qx,qy,qz\n";
}

void TrajectoryWriter::OnStep(const Simulation& simulation) {
  char line[256];
  for (int part = 0; part < simulation.part_count(); ++part) {
    const PartPose pose = simulation.pose(part);
    const auto& p = pose.position;
    const auto& q = pose.orientation;
    std::snprintf(line, sizeof(line), "%d,%.6f,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
                  simulation.steps(), simulation.time(), part, p.x(), p.y(), p.z(), q.w(), q.x(),
                  q.y(), q.z());
    out_ << line;
  }
}

Status TrajectoryWriter::status() const {
  if (!out_) return FailedPreconditionError(fmt::format("{}: cannot write", path_.string()));
  return Status::Ok();
}

}  // namespace ero
