#include "common/spec/spec_overrides.h"

#include <fmt/format.h>

#include "common/spec/spec_names.h"
#include "common/spec/spec_text.h"

namespace ero {

Status ApplyOverrides(const SpecOverrides& overrides, v1::ProjectSpec* spec) {
  if (overrides.generations) {
    if (*overrides.generations < 1) return InvalidArgumentError("--generations: must be at least 1");
    spec->set_generations(static_cast<std::uint32_t>(*overrides.generations));
  }
  if (overrides.population) {
    if (*overrides.population < 2) return InvalidArgumentError("--population: must be at least 2");
    spec->set_population_size(static_cast<std::uint32_t>(*overrides.population));
  }
  if (overrides.seed) spec->set_seed(*overrides.seed);
  if (!overrides.algorithm.empty()) {
    // The spec's names (spec_names.h): neat, ga, random, HIERARCHICAL_NEAT, ...
    const StatusOr<int> algorithm =
        EnumByName(*v1::ProjectSpec::Algorithm_descriptor(), overrides.algorithm, "algorithm");
    if (!algorithm.ok()) return algorithm.status().WithPrefix("--algorithm");
    spec->set_algorithm(static_cast<v1::ProjectSpec::Algorithm>(*algorithm));
    if (*algorithm == v1::ProjectSpec::STANDARD_GA) {
      // The standard GA as Sims ran it: from random creatures (A.1.1), not from single boxes.
      spec->set_initial_population(v1::ProjectSpec::RANDOM);
    }
  }
  return Status::Ok();
}

Status CheckOverrides(const SpecOverrides& overrides) {
  v1::ProjectSpec spec;
  return ApplyOverrides(overrides, &spec);
}

StatusOr<v1::ProjectSpec> LoadSpecWithOverrides(const std::string& path,
                                                const SpecOverrides& overrides) {
  ERO_RETURN_IF_ERROR(CheckOverrides(overrides));
  ERO_ASSIGN_OR_RETURN(v1::ProjectSpec spec, LoadSpecFile(path));
  ERO_RETURN_IF_ERROR(ApplyOverrides(overrides, &spec));
  return spec;
}

}  // namespace ero
