#include "client/commands/report_command.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <ostream>
#include <set>

#include "client/commands/creature_input.h"
#include "client/commands/run_folder.h"
#include "common/cli/exit_codes.h"
#include "common/genome/genome_proto.h"
#include "common/io/csv.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/spec/spec_text.h"
#include "common/web/report_page.h"
#include "ero/v1/results.pb.h"
#include "server/neat/compatibility.h"
#include "server/project/project.h"
#include "server/project/project_spec.h"
#include "server/project/results_writer.h"

namespace ero {
namespace {

namespace fs = std::filesystem;

// The generations whose bests are replayed: the best found, the last, and evenly spaced others
// up to `count` in all, in order.
std::vector<int> ChooseGenerations(const std::vector<double>& best, int count) {
  const int last = static_cast<int>(best.size()) - 1;
  if (last < 0 || count <= 0) return {};
  // The first generation whose best is the run's best.
  const int best_found =
      static_cast<int>(std::max_element(best.begin(), best.end()) - best.begin());
  if (count == 1) return {best_found};
  std::set<int> chosen = {best_found, last};
  for (int i = 0; i < count - 1 && static_cast<int>(chosen.size()) < count; ++i) {
    chosen.insert(static_cast<int>(std::lround(i * last / (count - 1.0))));
  }
  return {chosen.begin(), chosen.end()};
}

// The compatibility map (Fig. 2.16) of the final population, at most 150 rows.
StatusOr<std::string> FinalCompatibility(const fs::path& folder, const v1::ProjectSpec& spec,
                                         const GenomeLimits& limits) {
  const fs::path file = folder / "final_population.json";
  ERO_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(file));
  v1::PopulationRecord population;
  if (Status s = ParseJson(text, &population); !s.ok()) return s.WithPrefix(file.string());
  ERO_ASSIGN_OR_RETURN(const ProjectOptions options, ProjectFromSpec(spec));
  std::vector<Genome> genomes;
  std::vector<int> species;
  for (int i = 0; i < population.individuals_size(); ++i) {
    StatusOr<Genome> genome = FromProto(population.individuals(i).genome(), limits);
    if (!genome.ok()) {
      return genome.status().WithPrefix(fmt::format("{}: individuals[{}].genome", file.string(), i));
    }
    genomes.push_back(*std::move(genome));
    species.push_back(population.individuals(i).species());
  }
  const CompatibilityMap map = MapCompatibility(genomes, species, options.evolution.neat.distance,
                                                options.evolution.neat.limits, 150);
  return web::CompatibilityJson(map.population, static_cast<int>(population.generation()),
                                map.species, map.distance);
}

}  // namespace

int RunReport(const ReportArgs& args, std::ostream& out, std::ostream& err) {
  const fs::path folder = args.results_dir;
  if (args.steps_per_frame < 1) {
    err << "error: --frame-steps: must be at least 1, got " << args.steps_per_frame << "\n";
    return exit_code::kUsage;
  }
  if (args.replays < 0) {
    err << "error: --replays: must be at least 0, got " << args.replays << "\n";
    return exit_code::kUsage;
  }
  if (!fs::is_directory(folder) || !fs::exists(folder / "spec.txtpb")) {
    err << "error: " << folder.string() << ": not a results folder (no spec.txtpb)\n";
    return exit_code::kBadInput;
  }
  // The run's settings, as `ero view --project` uses them.
  GenomeLimits limits;
  const StatusOr<EvaluationPlan> plan = MakeEvaluationPlan({folder.string(), {}, {}, {}}, &limits);
  if (!plan.ok()) {
    err << "error: " << plan.status().message() << "\n";
    return exit_code::kBadInput;
  }
  const StatusOr<v1::ProjectSpec> spec = LoadSpecFile(folder / "spec.txtpb");
  if (!spec.ok()) {
    err << "error: " << spec.status().message() << "\n";
    return exit_code::kBadInput;
  }

  StatusOr<web::RunTables> read = web::ReadRunTables(folder);
  if (!read.ok()) {
    err << "error: " << read.status().message() << "\n";
    return exit_code::kBadInput;
  }
  web::RunTables tables = *std::move(read);
  // The compatibility map of the final population, when the run finished.
  if (fs::exists(folder / "final_population.json")) {
    StatusOr<std::string> compatibility = FinalCompatibility(folder, *spec, limits);
    if (!compatibility.ok()) {
      err << "error: " << compatibility.status().message() << "\n";
      return exit_code::kBadInput;
    }
    tables.compatibility = *std::move(compatibility);
  }
  StatusOr<web::RunData> data = web::MakeRunData(*spec, tables);
  if (!data.ok()) {
    err << "error: " << data.status().message() << "\n";
    return exit_code::kBadInput;
  }
  const int generations = tables.generations.rows();
  if (InspectFolder(folder) == FolderContents::kUnfinished) {
    // A run stopped before its end (run_folder.h): reported as far as it went.
    out << fmt::format("note: {} holds an unfinished run ({} of {} generations); the report shows "
                       "those, and `ero run` on its spec goes on\n",
                       folder.string(), generations, spec->generations());
  }
  if (generations == 0) {
    err << "error: " << (folder / "generations.csv").string() << ": no generation yet\n";
    return exit_code::kBadInput;
  }

  // The replays: each generation's best, evaluated as the run did (its first environment).
  std::vector<int> chosen = args.generations;
  for (int g : chosen) {
    if (g < 0 || g >= generations) {
      err << fmt::format("error: --generations: the run has generations 0 to {}, got {}\n",
                         generations - 1, g);
      return exit_code::kUsage;
    }
  }
  if (chosen.empty()) {
    chosen = ChooseGenerations(*tables.generations.Numbers("best_fitness"), args.replays);
  }
  for (int g : chosen) {
    const fs::path best = folder / "best" / BestFileName(g);
    StatusOr<Creature> creature = LoadCreature(best.string(), limits);
    if (!creature.ok() || !creature->record) {
      err << "error: " << (creature.ok() ? best.string() + ": not a recorded individual"
                                         : creature.status().message())
          << "\n";
      return exit_code::kBadInput;
    }
    const EvaluationSeed seed(creature->record->seed(), creature->record->learning_seed());
    data->replays.push_back({g, RecordReplay(*creature, *plan, 0, seed, args.steps_per_frame,
                                             fmt::format("generation {}", g))});
  }

  const std::string output =
      args.output.empty() ? (folder / "report.html").string() : args.output;
  const std::string page = web::ReportPage(*data);
  if (Status s = WriteTextFileAtomically(output, page); !s.ok()) {
    err << "error: -o: " << s.message() << "\n";
    return exit_code::kBadInput;
  }
  std::string list;
  for (int g : chosen) list += (list.empty() ? "" : ", ") + std::to_string(g);
  out << fmt::format("wrote {} ({:.1f} MB): {} generations, {} individuals, replays of the best "
                     "of generation{} {}\n",
                     output, static_cast<double>(page.size()) / 1e6, generations,
                     tables.individuals.rows(), chosen.size() == 1 ? "" : "s", list);
  return exit_code::kOk;
}

}  // namespace ero
