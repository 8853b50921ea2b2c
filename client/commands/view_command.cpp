#include "client/commands/view_command.h"

#include <fmt/format.h>

#include <filesystem>
#include <ostream>

#include "common/cli/exit_codes.h"
#include "common/evaluation/evaluation_result.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/web/replay_page.h"
#include "server/project/project.h"
#include "worker/sim/evaluation.h"

namespace ero {
namespace {

// Which of the plan's environments to show: the one --env names when the project has it (so
// its seed is the run's), else the first; `note` says which when there was a choice.
std::size_t ChooseEnvironment(const EvaluationPlan& plan, const std::optional<std::string>& name,
                              std::string* note) {
  if (plan.environments.size() <= 1) return 0;
  if (name) {
    for (std::size_t e = 0; e < plan.environments.size(); ++e) {
      if (plan.environments[e].name == *name) return e;
    }
  }
  std::string names;
  for (const Environment& environment : plan.environments) {
    names += (names.empty() ? "" : ", ") + environment.name;
  }
  *note = fmt::format("the project has {} environments ({}); showing {} (--env chooses)",
                      plan.environments.size(), names, plan.environments[0].name);
  return 0;
}

std::string DefaultOutput(const std::string& genome_path) {
  return std::filesystem::path(genome_path).stem().string() + ".html";
}

}  // namespace

int RunView(const ViewArgs& args, std::ostream& out, std::ostream& err) {
  if (args.steps_per_frame < 1) {
    err << "error: --frame-steps: must be at least 1, got " << args.steps_per_frame << "\n";
    return exit_code::kUsage;
  }
  // A project's environment is chosen among its own, keeping the run's seeds; --env naming
  // another replaces them, as in `ero simulate`.
  EvaluationFlags flags = args.evaluation;
  GenomeLimits limits;
  StatusOr<EvaluationPlan> plan = MakeEvaluationPlan(
      {flags.project, std::nullopt, flags.seconds, flags.fitness}, &limits);
  if (!plan.ok()) {
    err << "error: " << plan.status().message() << "\n";
    return exit_code::OfInput(plan.status());
  }
  bool in_project = false;
  if (flags.environment) {
    for (const Environment& environment : plan->environments) {
      in_project |= environment.name == *flags.environment;
    }
    if (!in_project) {
      plan = MakeEvaluationPlan(flags, &limits);
      if (!plan.ok()) {
        err << "error: " << plan.status().message() << "\n";
        return exit_code::OfInput(plan.status());
      }
    }
  }
  std::string note;
  const std::size_t environment = ChooseEnvironment(*plan, flags.environment, &note);

  StatusOr<Creature> creature = LoadCreature(args.genome_path, limits);
  if (!creature.ok()) {
    err << "error: " << creature.status().message() << "\n";
    return exit_code::kBadInput;
  }
  const std::string output = args.output.empty() ? DefaultOutput(args.genome_path) : args.output;

  // The run's own evaluation: its recorded seed, split per environment as the project does.
  const EvaluationSeed seed =
      args.seed ? EvaluationSeed(*args.seed, *args.seed)
      : creature->record
          ? EvaluationSeed(creature->record->seed(), creature->record->learning_seed())
          : EvaluationSeed(0, 0);
  std::string title = std::filesystem::path(args.genome_path).filename().string();
  if (creature->record) {
    title = fmt::format("{}, generation {}", title, creature->record->generation());
  }
  EvaluationResult result;
  const v1::Replay replay =
      RecordReplay(*creature, *plan, environment, seed, args.steps_per_frame, title, &result);
  const EvaluationOptions options = plan->For(environment);
  const bool comparable = replay.has_recorded_fitness();

  if (!args.replay_path.empty()) {
    const bool json = std::filesystem::path(args.replay_path).extension() == ".json";
    const std::string bytes = json ? ToJson(replay, false) + "\n" : replay.SerializeAsString();
    if (Status s = WriteTextFileAtomically(args.replay_path, bytes); !s.ok()) {
      err << "error: --replay: " << s.message() << "\n";
      return exit_code::kBadInput;
    }
  }
  const std::string page = web::ReplayPage(replay);
  if (Status s = WriteTextFileAtomically(output, page); !s.ok()) {
    err << "error: -o: " << s.message() << "\n";
    return exit_code::kBadInput;
  }

  if (!note.empty()) out << note << "\n";
  out << fmt::format("wrote {} ({:.1f} MB): {} parts, {} frames of {:g} s in {}\n", output,
                     static_cast<double>(page.size()) / 1e6, replay.parts_size(), replay.time_size(),
                     result.steps / static_cast<double>(options.physics.steps_per_second),
                     options.environment.name);
  out << fmt::format("fitness {:.9g}, final centre ({:.4f}, {:.4f}, {:.4f}), {}{}{}\n",
                     result.fitness, result.final_centre.x(), result.final_centre.y(),
                     result.final_centre.z(), StopReasonName(result.stop_reason),
                     result.stop_detail.empty() ? "" : ": ", result.stop_detail);
  if (!args.replay_path.empty()) out << "wrote " << args.replay_path << "\n";
  if (comparable) {
    const double recorded = creature->record->fitness();
    if (recorded != result.fitness) {
      out << fmt::format("recorded {:.9g} in generation {}: not reproduced{}\n", recorded,
                         creature->record->generation(),
                         flags.project.empty() ? " (pass --project with the run's folder)" : "");
      return exit_code::kNotReproduced;
    }
    out << fmt::format("recorded {:.9g} in generation {}: reproduced exactly\n", recorded,
                       creature->record->generation());
  }
  return 0;
}

}  // namespace ero
