// A project's settings: the ero.v1.ProjectSpec message (proto/ero/v1/spec.proto) read from a
// file or received by the server, checked, and turned into the structs the evolution core and
// the simulation use; and back, every default filled in, for the results folder.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/evaluation/evaluation_spec.h"
#include "common/status/status.h"
#include "ero/v1/spec.pb.h"
#include "server/neat/evolution.h"

namespace ero {

// 4.1: what selection sees. Novelty search replaces each score by the behaviour's novelty: the
// mean distance of its final position to the k nearest in an archive of past behaviours
// (Eq. 4.1); a behaviour more novel than the threshold joins the archive (Algorithm 4.1.1).
struct SearchOptions {
  bool novelty = false;
  int k = 15;                 // 4.2.3
  double threshold = 0.1;     // 4.2.3
  int archive_limit = 0;      // 4.2.3: 0 is unlimited; else the oldest entries go first
  int switch_generation = -1; // 4.3.2: from this generation on, fitness again; -1 never
};

struct ProjectOptions {
  std::string name = "project";
  std::uint64_t seed = 1;
  int generations = 150;  // 4.2.3
  EvolutionConfig evolution;
  EvaluationPlan evaluation;
  SearchOptions search;
  // Without lifetime learning an elite scores what it scored (Project::SeedOf): its results are
  // carried into the next generation instead of evaluated again (docs/performance.md, goal 3).
  // Not in the spec; false evaluates every individual (the tests compare the two).
  bool carry_elites = true;
};

// Whether a project of `options` carries its elites' results over: carry_elites, and no
// environment with lifetime learning (whose seed is the individual's own).
bool CarriesElites(const ProjectOptions& options);

// The options `spec` asks for, every absent field at its default; InvalidArgument naming the
// field (as "evaluation.physics.drag") when a value is out of range or inconsistent.
StatusOr<ProjectOptions> ProjectFromSpec(const v1::ProjectSpec& spec);

// The complete spec of `options`: ProjectFromSpec(SpecFromProject(o)) gives `o` back.
v1::ProjectSpec SpecFromProject(const ProjectOptions& options);

}  // namespace ero
