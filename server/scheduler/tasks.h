// A task as the scheduler leases it to a worker, and what the worker hands back.
#pragma once

#include <cstdint>
#include <memory>

#include "common/evaluation/evaluation_options.h"
#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome.h"
#include "ero/v1/replay.pb.h"
#include "ero/v1/spec.pb.h"
#include "server/project/project.h"

namespace ero {

// One task as a worker receives it.
struct LeasedTask {
  std::uint64_t task_id = 0;
  std::uint64_t project_id = 0;
  Task task;                   // generation, individual, environment, seeds
  // The individual's genome, copied once per generation outside the scheduler's lock and shared
  // by all its tasks (its environments, straggler copies), so that a lease copies none under the
  // lock (docs/performance.md, "Dispatch").
  std::shared_ptr<const Genome> shared_genome;
  const Genome& genome() const { return *shared_genome; }
  // With the task's environment; shared by every task of its project and environment, as is
  // `evaluation`, the same settings encoded once for the wire (task_codec.h).
  std::shared_ptr<const EvaluationOptions> options;
  std::shared_ptr<const v1::EvaluationSpec> evaluation;
  // A replay task (replay_jobs.h) when > 0: record the test, a frame every this many steps.
  int replay_steps_per_frame = 0;
};

struct TaskOutcome {
  std::uint64_t task_id = 0;
  EvaluationResult result;
  double wall_seconds = 0.0;   // the worker's time on it
  std::shared_ptr<const v1::Replay> replay;  // a replay task's recording
};

}  // namespace ero
