// A results folder as `ero run` and `ero experiment` find it (docs/results-folder.md): nothing
// yet, a finished run, or an unfinished one with its state, which a run goes on from:
//   FOLDER/.ero/state.db   the run's state database (server/state/state_db.h), a checkpoint
//                          after every generation, as a server keeps
//   FOLDER/.ero/lock       held by the process running it (common/io/dir_lock.h)
// A run that finishes removes .ero/: its folder is then what an undisturbed run writes.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome.h"
#include "common/status/status.h"
#include "ero/v1/spec.pb.h"
#include "server/project/project_spec.h"

namespace ero {

enum class FolderContents {
  kNothing,      // no folder, an empty one, or one with only a state folder and no database
  kFinished,     // a run with its final population and no state
  kUnfinished,   // a run with its state database: it can go on
  kUnresumable,  // a run without final population or state (stopped under ERO before 0.2)
  kOther,        // files that are no run's
  kFile,         // not a folder
};
FolderContents InspectFolder(const std::filesystem::path& folder);

std::filesystem::path RunStateFolder(const std::filesystem::path& folder);
std::filesystem::path RunStateDatabase(const std::filesystem::path& folder);
// Deletes the run's state (its database, the lock file, the state folder).
void RemoveRunState(const std::filesystem::path& folder);

// The first difference between two specs as run ("generations: 3 → 2"); empty when the same.
std::string SpecDifference(const v1::ProjectSpec& was, const v1::ProjectSpec& now);

// What a run leaves besides its folder, for summaries.
struct RunSummary {
  std::vector<double> best_fitness;  // per generation
  std::vector<double> best_so_far;   // per generation: the best of it and all before (4.3)
  std::vector<double> mean_fitness;  // per generation
  std::vector<int> coverage;         // per generation, cumulative (4.3.1)
  // The fittest individual of every generation and its evaluation seeds (before TaskSeed).
  std::vector<Genome> best_genomes;
  std::vector<EvaluationSeed> best_seeds;
  long evaluations = 0;
  // How the run began: -1 from its seed, else the generation it went on from (a resumed run);
  // `already_finished` when the folder held the run finished and nothing ran.
  int resumed_at = -1;
  bool already_finished = false;
};

// The summary of the finished run of `options` in `folder`, from its files (generations.csv,
// best/): DataLoss naming the file when one is missing, damaged or short of generations.
StatusOr<RunSummary> ReadRunSummary(const std::filesystem::path& folder,
                                    const ProjectOptions& options);

}  // namespace ero
