// robustness.csv in a results folder (docs/data.md): the integration check of every
// generation's best (EvaluationPlan::check, docs/physics.md), one row per generation in
// generation order, whatever order the checks come back in. A check is a pure function of the
// best's genome, seed and settings, so the file follows from the spec and seed as the rest of
// the folder does.
//
// Not thread-safe: its owner (the project's sink) calls it under the folder's lock.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/evaluation/evaluation_options.h"
#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome.h"
#include "common/status/status.h"

namespace ero {

// A generation's best to be tested at the check's integration.
struct CheckRequest {
  int generation = 0;
  std::uint64_t id = 0;  // the individual
  Genome genome;
  EvaluationSeed seed;   // its seeds (split per environment as its tasks' were)
  double fitness = 0.0;  // what the run recorded
};

// What the check of a generation's best found.
struct CheckReport {
  int generation = 0;
  std::uint64_t id = 0;
  double fitness = 0.0;         // as recorded, with the run's integration
  int substeps = 0;             // ODE steps per step of the check
  bool checked = false;         // false: the check was given up (`error` says why)
  double robust_fitness = 0.0;  // at `substeps`, the minimum over the environments
  bool alarm = false;           // robust_fitness below (1 - alarm_loss) of fitness
  bool repeated = false;        // the same test as the check before (the same best again)
  std::string error;
};

// The share of its fitness a checked best keeps (1 for a best of no fitness).
double KeptShare(const CheckReport& report);

class RobustnessFile {
 public:
  static constexpr const char kName[] = "robustness.csv";

  // A new file (the header alone) in `folder`, replacing one there.
  static StatusOr<std::unique_ptr<RobustnessFile>> Create(const std::filesystem::path& folder);
  // The file of a run resumed with generations 0 .. finished - 1 done: rows of later
  // generations dropped. None when the folder has no such file (the run checks no best).
  static StatusOr<std::unique_ptr<RobustnessFile>> Resume(const std::filesystem::path& folder,
                                                          int finished);

  // A generation's check: written once every generation before it is; a generation already
  // written is passed over.
  Status Write(const CheckReport& report);
  // The generations 0 .. finished - 1 without a row, as their best/ records ask.
  StatusOr<std::vector<CheckRequest>> Unchecked(int finished) const;

 private:
  RobustnessFile(std::filesystem::path folder, int next) : folder_(std::move(folder)), next_(next) {}
  Status Append(const CheckReport& report);

  std::filesystem::path folder_;
  int next_ = 0;                          // the first generation without a row
  std::map<int, CheckReport> held_;       // later ones, waiting for it
};

}  // namespace ero
