#include "client/commands/creature_input.h"

#include <fmt/format.h>

#include <filesystem>

#include "common/genome/genome_io.h"
#include "common/genome/genome_proto.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/spec/spec_names.h"
#include "common/spec/spec_text.h"
#include "server/project/project.h"
#include "server/project/project_spec.h"
#include "worker/sim/evaluation.h"
#include "worker/sim/replay_recorder.h"

namespace ero {

StatusOr<Creature> LoadCreature(const std::string& path, const GenomeLimits& limits) {
  ERO_ASSIGN_OR_RETURN(std::string text, ReadTextFile(path));
  Creature creature;
  creature.path = path;
  v1::IndividualRecord record;
  if (ParseJson(text, &record).ok() && record.has_genome()) {
    StatusOr<Genome> genome = FromProto(record.genome(), limits);
    if (!genome.ok()) return genome.status().WithPrefix(fmt::format("{}: genome", path));
    creature.genome = *std::move(genome);
    creature.record = std::move(record);
    return creature;
  }
  StatusOr<Genome> genome = ParseGenomeJson(text, limits);
  if (!genome.ok()) return genome.status().WithPrefix(path);
  creature.genome = *std::move(genome);
  return creature;
}

StatusOr<EvaluationPlan> MakeEvaluationPlan(const EvaluationFlags& args, GenomeLimits* limits) {
  EvaluationPlan plan;
  plan.environments = {Environment{}};
  if (!args.project.empty()) {
    std::filesystem::path spec_path = args.project;
    if (std::filesystem::is_directory(spec_path)) spec_path /= "spec.txtpb";
    StatusOr<v1::ProjectSpec> spec = LoadSpecFile(spec_path);
    if (!spec.ok()) return spec.status().WithPrefix("--project");
    StatusOr<ProjectOptions> options = ProjectFromSpec(*spec);
    if (!options.ok()) return options.status().WithPrefix(fmt::format("--project: {}", spec_path.string()));
    plan = options->evaluation;
    *limits = options->evolution.neat.limits;
  }
  if (args.environment) {
    const auto environment = Environment::Named(*args.environment);
    if (!environment) {
      return InvalidArgumentError("--env: " + Environment::Unknown(*args.environment));
    }
    plan.environments = {*environment};
  }
  if (args.seconds) plan.base.seconds = *args.seconds;
  if (args.fitness) {
    // The spec's names (spec_names.h): distance, SPEED, ...
    StatusOr<int> measure =
        EnumByName(*v1::EvaluationSpec::Fitness_descriptor(), *args.fitness, "measure");
    if (!measure.ok()) return measure.status().WithPrefix("--fitness");
    switch (static_cast<v1::EvaluationSpec::Fitness>(*measure)) {
      case v1::EvaluationSpec::SPEED:
        plan.base.fitness = FitnessMeasure::kSpeed;
        break;
      case v1::EvaluationSpec::TARGET:
        plan.base.fitness = FitnessMeasure::kTarget;
        break;
      default:
        plan.base.fitness = FitnessMeasure::kDistance;
    }
  }
  for (std::size_t e = 0; e < plan.environments.size(); ++e) {
    if (Status s = ValidateEvaluationOptions(plan.For(e)); !s.ok()) {
      // Of the flags only --seconds can be out of range.
      if (args.seconds) return InvalidArgumentError("--" + s.message());
      return s.WithPrefix("the project's evaluation");
    }
  }
  return plan;
}

v1::Replay RecordReplay(const Creature& creature, const EvaluationPlan& plan,
                        std::size_t environment, const EvaluationSeed& seed, int steps_per_frame,
                        const std::string& title, EvaluationResult* result) {
  EvaluationResult evaluated;
  v1::Replay replay = RecordTest(creature.genome, plan.For(environment),
                                 TaskSeed(seed, environment), steps_per_frame, title, &evaluated);
  if (creature.record && plan.environments.size() == 1) {
    replay.set_recorded_fitness(creature.record->fitness());
    replay.set_has_recorded_fitness(true);
  }
  if (result) *result = evaluated;
  return replay;
}

}  // namespace ero
