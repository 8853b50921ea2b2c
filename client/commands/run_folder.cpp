#include "client/commands/run_folder.h"

#include <fmt/format.h>
#include <google/protobuf/util/message_differencer.h>

#include <system_error>

#include "common/genome/genome_proto.h"
#include "common/io/csv.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "ero/v1/results.pb.h"
#include "server/project/results_writer.h"
#include "server/state/state_db.h"

namespace ero {

namespace fs = std::filesystem;

fs::path RunStateFolder(const fs::path& folder) { return folder / kRunStateFolder; }

fs::path RunStateDatabase(const fs::path& folder) { return RunStateFolder(folder) / "state.db"; }

FolderContents InspectFolder(const fs::path& folder) {
  std::error_code ec;
  if (!fs::exists(folder, ec)) return FolderContents::kNothing;
  if (!fs::is_directory(folder, ec)) return FolderContents::kFile;
  if (fs::exists(RunStateDatabase(folder), ec)) return FolderContents::kUnfinished;
  if (fs::exists(folder / "spec.txtpb", ec)) {
    return fs::exists(folder / "final_population.json", ec) ? FolderContents::kFinished
                                                            : FolderContents::kUnresumable;
  }
  // What a run stopped before writing its spec leaves is nothing yet.
  return HoldsOnlyRunLeftovers(folder) ? FolderContents::kNothing : FolderContents::kOther;
}

void RemoveRunState(const fs::path& folder) {
  StateDb::Remove(RunStateDatabase(folder));
  std::error_code ec;
  fs::remove_all(RunStateFolder(folder), ec);
}

std::string SpecDifference(const v1::ProjectSpec& was, const v1::ProjectSpec& now) {
  std::string report;
  google::protobuf::util::MessageDifferencer differencer;
  differencer.ReportDifferencesToString(&report);
  if (differencer.Compare(was, now)) return "";
  // "modified: generations: 3 -> 2": the first line, without its kind.
  std::string first = report.substr(0, report.find('\n'));
  if (const std::size_t colon = first.find(": "); colon != std::string::npos) {
    first = first.substr(colon + 2);
  }
  if (const std::size_t arrow = first.find(" -> "); arrow != std::string::npos) {
    first.replace(arrow, 4, " → ");
  }
  return first;
}

StatusOr<RunSummary> ReadRunSummary(const fs::path& folder, const ProjectOptions& options) {
  ERO_ASSIGN_OR_RETURN(const CsvTable csv, CsvTable::Read(folder / "generations.csv"));
  ERO_ASSIGN_OR_RETURN(const std::vector<double> best_fitness, csv.Numbers("best_fitness"));
  ERO_ASSIGN_OR_RETURN(const std::vector<double> best_so_far, csv.Numbers("best_so_far"));
  ERO_ASSIGN_OR_RETURN(const std::vector<double> mean_fitness, csv.Numbers("mean_fitness"));
  ERO_ASSIGN_OR_RETURN(const std::vector<double> coverage, csv.Numbers("coverage"));
  ERO_ASSIGN_OR_RETURN(const std::vector<double> evaluations, csv.Numbers("evaluations"));
  if (csv.rows() != options.generations) {
    return DataLossError(fmt::format("{}: {} generations, the spec asks for {}",
                                     (folder / "generations.csv").string(), csv.rows(),
                                     options.generations));
  }
  RunSummary run;
  for (int row = 0; row < csv.rows(); ++row) {
    run.best_fitness.push_back(best_fitness[row]);
    run.best_so_far.push_back(best_so_far[row]);
    run.mean_fitness.push_back(mean_fitness[row]);
    run.coverage.push_back(static_cast<int>(coverage[row]));
    run.evaluations += static_cast<long>(evaluations[row]);
    // The generation's best, for --cross-environments.
    const fs::path path = folder / "best" / BestFileName(row);
    ERO_ASSIGN_OR_RETURN(const std::string json, ReadTextFile(path));
    v1::IndividualRecord best;
    if (const Status parsed = ParseJson(json, &best); !parsed.ok()) {
      return DataLossError(fmt::format("{}: {}", path.string(), parsed.message()));
    }
    StatusOr<Genome> genome = FromProto(best.genome(), options.evolution.neat.limits);
    if (!genome.ok()) return genome.status().WithPrefix(path.string());
    run.best_genomes.push_back(*std::move(genome));
    run.best_seeds.push_back(EvaluationSeed(best.seed(), best.learning_seed()));
  }
  return run;
}

}  // namespace ero
