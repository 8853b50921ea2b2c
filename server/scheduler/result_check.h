// What the server checks of every result before it stores it (issue 12, docs/reliability.md
// "Hostile workers"): a worker is trusted to have evaluated, not to tell the truth, so a result
// must be one an evaluation of this task can produce.
#pragma once

#include <string>

#include "common/evaluation/evaluation_options.h"
#include "common/genome/genome.h"
#include "server/scheduler/tasks.h"

namespace ero {

// Empty when `outcome` could come from evaluating `genome` under `options`; else what is
// wrong with it, naming the field: a number that is not finite or out of range, more steps
// than the test has, parts or a volume other than the genome's phenotype has (with the learned
// sizes when learning ran), learned sizes for another genome, a wall time beyond
// `max_wall_seconds`.
std::string ResultProblem(const TaskOutcome& outcome, const Genome& genome,
                          const EvaluationOptions& options, double max_wall_seconds);

// Whether two results of one task are the same, field for field (evaluation is deterministic:
// two honest workers give the same bytes).
bool SameResult(const EvaluationResult& a, const EvaluationResult& b);

}  // namespace ero
