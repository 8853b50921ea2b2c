// What `ero simulate` and `ero view` read: a creature file (a genome, or an individual a run
// recorded) and the evaluation settings (a project's, or the defaults, with the flags').
#pragma once

#include <optional>
#include <string>

#include "common/evaluation/evaluation_result.h"
#include "common/evaluation/evaluation_spec.h"
#include "common/genome/genome.h"
#include "common/genome/genome_limits.h"
#include "common/status/status.h"
#include "ero/v1/replay.pb.h"
#include "ero/v1/results.pb.h"

namespace ero {

// A genome file or an individual a run recorded (ero.v1.IndividualRecord).
struct Creature {
  std::string path;
  Genome genome;
  std::optional<v1::IndividualRecord> record;
};

// Reads `path` as a recorded individual, else as a genome; errors name the file.
StatusOr<Creature> LoadCreature(const std::string& path, const GenomeLimits& limits);

// The evaluation flags both commands take.
struct EvaluationFlags {
  std::string project;                     // a results folder or a spec file
  std::optional<std::string> environment;  // water | sea-floor | low-viscosity | barrier
  std::optional<double> seconds;
  std::optional<std::string> fitness;      // distance | speed | target
};

// The evaluation settings: the project's, or the defaults, with the flags' overrides (--env
// replaces the environments with the one named); and the genome limits the project's genomes
// were made under. Errors name the flag.
StatusOr<EvaluationPlan> MakeEvaluationPlan(const EvaluationFlags& flags, GenomeLimits* limits);

// `creature` evaluated as the plan's environment `environment` with `seed` (split per
// environment as the project does, TaskSeed), recorded as a replay titled `title`, every
// `steps_per_frame` steps. A recorded individual of a one-environment plan carries its recorded
// fitness (with several, the recorded one is their minimum, 3.4, and is not comparable).
// `result` receives the evaluation's result when given.
v1::Replay RecordReplay(const Creature& creature, const EvaluationPlan& plan,
                        std::size_t environment, const EvaluationSeed& seed, int steps_per_frame,
                        const std::string& title, EvaluationResult* result = nullptr);

}  // namespace ero
