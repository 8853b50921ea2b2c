// Calibration of the open physics points (docs/physics.md): evaluates genome files over a grid
// of drag coefficients and torque scales and prints the distance swum, or the watchdog's reason
// for stopping, so the defaults can be chosen against the thesis's swimming speeds.
//
//   calibrate [--seconds S] [--density D] GENOME.json...          the grid
//   calibrate [--seconds S] [--density D] --at DRAG TORQUE GENOME.json...
//                                        one point, with peak speeds and the widest joint gap
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "genome/genome_io.h"
#include "sim/evaluation.h"

namespace {

// The largest part speed, spin and joint gap seen during a run.
class Peaks : public ero::StepObserver {
 public:
  void OnStep(const ero::Simulation& sim) override {
    for (int p = 0; p < sim.part_count(); ++p) {
      speed = std::max(speed, sim.linear_velocity(p).norm());
      spin = std::max(spin, sim.angular_velocity(p).norm());
    }
    gap = std::max(gap, sim.max_joint_gap());
  }
  double speed = 0.0;
  double spin = 0.0;
  double gap = 0.0;
};

// "12.34" for a finished run, else the first letters of the stop reason.
std::string Cell(const ero::EvaluationResult& r) {
  char text[32];
  if (r.stop_reason == ero::StopReason::kFinished) {
    std::snprintf(text, sizeof(text), "%7.2f", r.fitness);
  } else {
    std::snprintf(text, sizeof(text), "%7s", std::string(ero::StopReasonName(r.stop_reason)).substr(0, 7).c_str());
  }
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  ero::EvaluationOptions base;
  std::vector<std::string> files;
  double at_drag = -1.0;
  double at_torque = -1.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) {
      base.seconds = std::atof(argv[++i]);
    } else if (a == "--density" && i + 1 < argc) {
      base.physics.density = std::atof(argv[++i]);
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
    const auto genome = ero::LoadGenomeFile(file);
    if (!genome.ok()) {
      std::fprintf(stderr, "%s\n", genome.status().ToString().c_str());
      return 1;
    }
    auto evaluate = [&](double drag, double torque, Peaks* peaks) {
      ero::EvaluationOptions options = base;
      options.physics.drag = drag;
      options.physics.torque_per_mass = torque;
      return ero::Evaluate(*genome, options, 1, peaks);
    };
    if (at_drag > 0.0) {
      Peaks peaks;
      const ero::EvaluationResult r = evaluate(at_drag, at_torque, &peaks);
      std::printf("%s: %.3f m, %s %s; peak part speed %.2f m/s, spin %.2f rad/s, gap %.3f m\n",
                  file.c_str(), r.fitness, std::string(ero::StopReasonName(r.stop_reason)).c_str(),
                  r.stop_detail.c_str(), peaks.speed, peaks.spin, peaks.gap);
      continue;
    }
    std::printf("%s: distance in %g s (m); rows: drag, columns: torque per mass\n", file.c_str(),
                base.seconds);
    std::printf("%7s", "drag");
    for (double t : torques) std::printf(" %7.0f", t);
    std::printf("\n");
    for (double d : drags) {
      std::printf("%7.2f", d);
      for (double t : torques) std::printf(" %s", Cell(evaluate(d, t, nullptr)).c_str());
      std::printf("\n");
    }
  }
  return 0;
}
