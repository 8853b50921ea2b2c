// The evaluation part of a spec (ero.v1.EvaluationSpec): read, checked and turned into the
// options of each environment's evaluation, and back. A project spec holds one; so does every
// task a worker receives (with the one environment it evaluates).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "common/evaluation/evaluation_options.h"
#include "common/status/status.h"
#include "ero/v1/spec.pb.h"

namespace ero {

// The integration check of every generation's best during a run (docs/physics.md, "The
// integration check"): its test again at `substeps` ODE steps per step, every environment,
// its own seeds; a best that keeps less than 1 - alarm_loss of its fitness raises the alarm.
struct RunCheckOptions {
  int substeps = 16;        // 0: no check
  double alarm_loss = 0.1;  // share of the fitness lost at which the alarm is raised
};

// How each individual is evaluated: every environment in turn, the minimum fitness kept (3.4).
struct EvaluationPlan {
  EvaluationOptions base;                 // everything but the environment
  std::vector<Environment> environments;  // at least one
  RunCheckOptions check;                  // of each generation's best

  // The options for environment `index`.
  EvaluationOptions For(std::size_t index) const;
};

// The plan `spec` asks for, every absent field at its default (no environment: one "water");
// InvalidArgument naming the field under `path` (as "evaluation.physics.drag") when a value is
// out of range or inconsistent.
StatusOr<EvaluationPlan> EvaluationFromSpec(const v1::EvaluationSpec& spec,
                                            const std::string& path = "evaluation");

// The complete spec of `plan`: EvaluationFromSpec(SpecFromEvaluation(p)) gives `p` back.
v1::EvaluationSpec SpecFromEvaluation(const EvaluationPlan& plan);

}  // namespace ero
