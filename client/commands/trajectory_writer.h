// Writes every part's pose at every step as CSV (step,time_s,part,x_m,y_m,z_m,qw,qx,qy,qz), one row per
// part and step, for viewers and plots.
#pragma once

#include <filesystem>
#include <fstream>

#include "common/status/status.h"
#include "worker/sim/evaluation.h"

namespace ero {

class TrajectoryWriter : public StepObserver {
 public:
  // Opens `path` for writing; check status() before use.
  explicit TrajectoryWriter(const std::filesystem::path& path);

  void OnStep(const Simulation& simulation) override;
  // OK while every row so far was written.
  Status status() const;

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace ero
