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

// How each individual is evaluated: every environment in turn, the minimum fitness kept (3.4).
struct EvaluationPlan {
  EvaluationOptions base;                 // everything but the environment
  std::vector<Environment> environments;  // at least one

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
