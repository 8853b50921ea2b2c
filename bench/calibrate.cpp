// Calibration of the open physics points (docs/physics.md): evaluates genome files over a grid of
// drag coefficients and torque scales and prints distance, top speed reached and the watchdog's
// verdict, so the defaults can be chosen against the thesis's swimming speeds.
//
//   calibrate [--seconds S] GENOME.json...
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "genome/genome_io.h"
#include "sim/evaluation.h"

namespace {

// Records the largest linear and angular speed of any part.
class PeakSpeeds : public ero::StepObserver {
 public:
  void OnStep(const ero::Simulation& sim) override {
    for (int p = 0; p < sim.part_count(); ++p) {
      peak_speed = std::max(peak_speed, sim.linear_velocity(p).norm());
      peak_spin = std::max(peak_spin, sim.angular_velocity(p).norm());
    }
    peak_gap = std::max(peak_gap, sim.max_joint_gap());
  }
  double peak_speed = 0.0;
  double peak_spin = 0.0;
  double peak_gap = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  double seconds = 60.0;
  std::vector<std::string> files;
  double at_drag = -1.0;
  double at_torque = -1.0;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (a == "--at" && i + 2 < argc) {
      at_drag = std::atof(argv[++i]);
      at_torque = std::atof(argv[++i]);
    } else {
      files.push_back(a);
    }
  }
  const std::vector<double> drags = {0.25, 0.5, 1.0, 2.0};
  const std::vector<double> torques = {4.0, 8.0, 16.0, 32.0, 64.0};
  for (const std::string& file : files) {
    auto genome = ero::LoadGenomeFile(file);
    if (!genome.ok()) {
      std::fprintf(stderr, "%s\n", genome.status().ToString().c_str());
      return 1;
    }
    if (at_drag > 0.0) {
      ero::EvaluationOptions options;
      options.seconds = seconds;
      options.physics.drag = at_drag;
      options.physics.torque_per_mass = at_torque;
      if (const char* d = std::getenv("ERO_DENSITY")) options.physics.density = std::atof(d);
      PeakSpeeds peak;
      const ero::EvaluationResult r = ero::Evaluate(*genome, options, 1, &peak);
      std::printf("%s: %.3f m, %s %s; peak part speed %.2f m/s, spin %.2f rad/s, gap %.3f m\n",
                  file.c_str(), r.fitness, std::string(ero::StopReasonName(r.stop_reason)).c_str(),
                  r.stop_detail.c_str(), peak.peak_speed, peak.peak_spin, peak.peak_gap);
      continue;
    }
    std::printf("%s: distance in %.0f s (m); rows drag, columns torque per mass\n", file.c_str(),
                seconds);
    std::printf("%8s", "drag");
    for (double t : torques) std::printf(" %12.2f", t);
    std::printf("\n");
    for (double d : drags) {
      std::printf("%8.2f", d);
      for (double t : torques) {
        ero::EvaluationOptions options;
        options.seconds = seconds;
        options.physics.drag = d;
        options.physics.torque_per_mass = t;
        PeakSpeeds peak;
        const ero::EvaluationResult r = ero::Evaluate(*genome, options, 1, &peak);
        std::printf(" %7.2f%-5s", r.fitness,
                    r.stop_reason == ero::StopReason::kFinished
                        ? ""
                        : (" " + std::string(ero::StopReasonName(r.stop_reason)).substr(0, 4)).c_str());
      }
      std::printf("\n");
    }
  }
  return 0;
}
