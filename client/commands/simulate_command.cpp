#include "client/commands/simulate_command.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <ostream>

#include "client/commands/creature_input.h"
#include "client/commands/trajectory_writer.h"
#include "common/cli/exit_codes.h"
#include "common/concurrency/thread_pool.h"
#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome_io.h"
#include "common/genome/genome_proto.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "ero/v1/results.pb.h"
#include "server/project/project.h"
#include "server/project/project_spec.h"
#include "worker/sim/evaluation.h"
#include "worker/sim/integration_check.h"

namespace ero {
namespace {

void PrintReport(const Creature& creature, const EvaluationOptions& options,
                 const EvaluationResult& result, std::ostream& out) {
  const char* unit = options.fitness == FitnessMeasure::kSpeed ? "m/s" : "m";
  if (!result.learned_sizes.empty()) {
    out << fmt::format("learning     {} steps of {:g} s, then the test with the best sizes\n",
                       options.learning.steps, options.learning.step_seconds);
  }
  out << fmt::format("genome       {}\n", creature.path)
      << fmt::format("environment  {}, {:g} s\n", options.environment.name, options.seconds)
      << fmt::format("parts        {} (volume {:.4g} m^3)\n", result.parts, result.volume)
      << fmt::format("fitness      {:.6g} {}\n", result.fitness, unit)
      << fmt::format("start        ({:.4f}, {:.4f}, {:.4f})\n", result.start_centre.x(),
                     result.start_centre.y(), result.start_centre.z())
      << fmt::format("final        ({:.4f}, {:.4f}, {:.4f})\n", result.final_centre.x(),
                     result.final_centre.y(), result.final_centre.z())
      << fmt::format("steps        {} of {}\n", result.steps, result.max_steps)
      << fmt::format("body         {} driven joint{}; reflection {}, recursion {}\n",
                     result.driven_joints, result.driven_joints == 1 ? "" : "s",
                     result.reflection ? "yes" : "no", result.recursion ? "yes" : "no")
      << fmt::format("gait         largest one-way turn {:.3g} rad{}; travelling wave {}; "
                     "widest joint gap {:.3g} m\n",
                     result.max_turn, result.max_turn > kRotorTurn ? " (a rotor)" : "",
                     result.wave_joints > 0 ? fmt::format("along {} joints", result.wave_joints)
                                            : std::string("none"),
                     result.max_gap)
      << fmt::format("stopped      {}{}{}\n", StopReasonName(result.stop_reason),
                     result.stop_detail.empty() ? "" : ": ", result.stop_detail);
}

// The integration check of one creature, as text or as one line of JSON.
void PrintCheck(const Creature& creature, const EvaluationPlan& plan, const IntegrationCheck& check,
                bool json, std::ostream& out) {
  const int planned = plan.base.physics.substeps;
  if (json) {
    std::string rows;
    for (const IntegrationRow& row : check.rows) {
      std::string seeds;
      for (double f : row.fitness) seeds += fmt::format("{}{:.9g}", seeds.empty() ? "" : ",", f);
      // (A creature of no fitness that moves at a finer step keeps an unbounded share: null.)
      const std::string kept = std::isfinite(row.kept) ? fmt::format("{:.6g}", row.kept) : "null";
      rows += fmt::format("{}{{\"substeps\":{},\"fitness\":[{}],\"mean\":{:.9g},\"cv\":{:.6g},"
                          "\"kept\":{}}}",
                          rows.empty() ? "" : ",", row.substeps, seeds, row.mean, row.cv, kept);
    }
    out << fmt::format("{{\"genome\":{},\"fitness\":{:.9g},\"substeps\":{},\"rows\":[{}]}}\n",
                       JsonString(creature.path), check.fitness, planned, rows);
    return;
  }
  const std::size_t seeds = check.rows.empty() ? 0 : check.rows.front().fitness.size();
  out << fmt::format("check        {}: fitness {:.6g} at {} ODE step{} per step (the plan's)\n",
                     creature.path, check.fitness, planned, planned == 1 ? "" : "s")
      << fmt::format("{:>10} {:>14} {:>8} {:>16} {:>7}\n", "substeps", "own seed", "kept",
                     fmt::format("mean of {}", seeds), "cv");
  for (const IntegrationRow& row : check.rows) {
    out << fmt::format("{:>10} {:>14.6g} {:>7.1f}% {:>16.6g} {:>6.1f}%\n", row.substeps,
                       row.fitness.front(), 100.0 * row.kept, row.mean, 100.0 * row.cv);
  }
}

// The seeds a creature is tested with: --seed, else its recorded ones, else 0.
EvaluationSeed SeedFor(const SimulateArgs& args, const Creature& creature) {
  if (args.seed) return EvaluationSeed(*args.seed, *args.seed);
  if (creature.record) {
    return EvaluationSeed(creature.record->seed(), creature.record->learning_seed());
  }
  return EvaluationSeed(0, 0);
}

// --check: the integration check of each creature in turn.
int RunChecks(const SimulateArgs& args, const EvaluationPlan& plan,
              const std::vector<Creature>& creatures, std::ostream& out, std::ostream& err) {
  if (!args.trajectory_path.empty()) {
    err << "error: --check: cannot be combined with --trajectory\n";
    return exit_code::kUsage;
  }
  if (args.check_seeds < 1 || args.check_seeds > 1000 || args.check_substeps.empty()) {
    err << fmt::format("error: --check-seeds: must be in [1, 1000], got {}\n", args.check_seeds);
    return exit_code::kUsage;
  }
  for (int k : args.check_substeps) {
    if (k < 1 || k > 64) {
      err << fmt::format("error: --check-substeps: each must be in [1, 64], got {}\n", k);
      return exit_code::kUsage;
    }
  }
  ThreadPool pool(args.threads > 0 ? args.threads : ThreadPool::HardwareThreads());
  const CheckJobs run_all = [&pool](std::vector<std::function<void()>>& jobs) {
    pool.ParallelFor(jobs.size(), [&jobs](std::size_t i) { jobs[i](); });
  };
  for (const Creature& creature : creatures) {
    const EvaluationSeed seed = SeedFor(args, creature);
    std::vector<EvaluationSeed> seeds;
    for (std::size_t e = 0; e < plan.environments.size(); ++e) seeds.push_back(TaskSeed(seed, e));
    const IntegrationCheck check = CheckIntegration(
        creature.genome, plan, seeds, {args.check_substeps, args.check_seeds}, run_all);
    PrintCheck(creature, plan, check, args.json, out);
  }
  return exit_code::kOk;
}

}  // namespace

int RunSimulate(const SimulateArgs& args, std::ostream& out, std::ostream& err) {
  GenomeLimits limits;
  const StatusOr<EvaluationPlan> plan = MakeEvaluationPlan(
      {args.project, args.environment, args.seconds, args.fitness}, &limits);
  if (!plan.ok()) {
    err << "error: " << plan.status().message() << "\n";
    return exit_code::OfInput(plan.status());
  }
  if (args.genome_paths.empty()) {
    err << "error: no genome file given\n";
    return exit_code::kUsage;
  }
  if (!args.trajectory_path.empty() &&
      (args.genome_paths.size() != 1 || plan->environments.size() != 1)) {
    err << "error: --trajectory: needs exactly one genome and one environment, got "
        << args.genome_paths.size() << " and " << plan->environments.size() << "\n";
    return exit_code::kUsage;
  }
  // Load everything first, so a bad file stops the command before any simulation.
  std::vector<Creature> creatures;
  for (const std::string& path : args.genome_paths) {
    StatusOr<Creature> creature = LoadCreature(path, limits);
    if (!creature.ok()) {
      err << "error: " << creature.status().message() << "\n";
      return exit_code::kBadInput;
    }
    creatures.push_back(*std::move(creature));
  }
  std::unique_ptr<TrajectoryWriter> trajectory;
  if (!args.trajectory_path.empty()) {
    trajectory = std::make_unique<TrajectoryWriter>(args.trajectory_path);
    if (const Status s = trajectory->status(); !s.ok()) {
      err << "error: --trajectory: " << s.message() << "\n";
      return exit_code::kBadInput;
    }
  }

  if (args.check) return RunChecks(args, *plan, creatures, out, err);

  const bool table = creatures.size() > 1 && !args.json;
  if (table) {
    out << fmt::format("{:<40} {:>6} {:>12} {:>11}  {}\n", "genome", "parts", "fitness", "steps",
                       "stopped");
  }
  bool all_reproduced = true;
  for (const Creature& creature : creatures) {
    const EvaluationSeed seed = SeedFor(args, creature);
    // Every environment in turn; the minimum fitness counts (3.4).
    std::vector<EvaluationResult> results;
    for (std::size_t e = 0; e < plan->environments.size(); ++e) {
      results.push_back(Evaluate(creature.genome, plan->For(e), TaskSeed(seed, e), trajectory.get()));
    }
    const EvaluationResult* worst = &WorstEvaluation(results);
    const double fitness = worst->fitness;
    for (std::size_t e = 0; e < results.size(); ++e) {
      if (args.json) {
        out << ToScriptJson(ToProto(results[e]), /*pretty=*/false);
      } else if (!table) {
        PrintReport(creature, plan->For(e), results[e], out);
      }
    }
    if (table) {
      out << fmt::format("{:<40} {:>6} {:>12.6g} {:>5}/{:<5}  {}\n", creature.path, worst->parts,
                         fitness, worst->steps, worst->max_steps,
                         StopReasonName(worst->stop_reason));
    } else if (!args.json && results.size() > 1) {
      out << fmt::format("fitness      {:.6g} (the minimum over {} environments)\n", fitness,
                         results.size());
    }
    if (creature.record) {
      const double recorded = creature.record->fitness();
      const bool same = recorded == fitness;
      all_reproduced &= same;
      if (!args.json) {
        out << fmt::format("recorded     {:.9g} in generation {}: {}{}\n", recorded,
                           creature.record->generation(),
                           same ? "reproduced exactly" : fmt::format("now {:.9g}", fitness),
                           same || !args.project.empty()
                               ? ""
                               : " (pass --project with the run's folder to use its settings)");
      }
    }
  }
  if (trajectory) {
    if (const Status s = trajectory->status(); !s.ok()) {
      err << "error: --trajectory: " << s.message() << "\n";
      return exit_code::kBadInput;
    }
  }
  return all_reproduced ? exit_code::kOk : exit_code::kNotReproduced;
}

}  // namespace ero
