// The results folder of a run (docs/results-folder.md):
//   spec.txtpb            the spec as run, every default filled in
//   generations.csv       one row per generation: best, mean, species, threshold, ...
//   individuals.csv       one row per individual and generation
//   species.csv           one row per species and generation
//   best/gen_NNNN.json    the fittest individual of each generation (ero.v1.IndividualRecord)
//   final_population.json the last generation, evaluated (ero.v1.PopulationRecord)
//   .ero/                 `ero run`'s state while the run is unfinished (client/commands/
//                         run_folder.h); gone once it finishes
// Everything in it follows from the spec and seed: no timings, no host names.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <memory>
#include <string>

#include "common/status/status.h"
#include "ero/v1/results.pb.h"
#include "ero/v1/spec.pb.h"
#include "server/project/project.h"

namespace ero {

// The folder inside a results folder where `ero run` keeps the run's state until it finishes.
inline constexpr const char kRunStateFolder[] = ".ero";

// Whether `folder` holds nothing but what a run stopped before writing its spec leaves: `ero
// run`'s state, an empty best/, spec.txtpb.tmp.
bool HoldsOnlyRunLeftovers(const std::filesystem::path& folder);

class ResultsWriter {
 public:
  // Creates `folder` and writes the spec. A folder that already holds a run is refused unless
  // `overwrite`, in which case its run files are removed first. A folder holding only a run's
  // leftovers but no spec (a run stopped as it began) counts as empty.
  static StatusOr<std::unique_ptr<ResultsWriter>> Create(const std::filesystem::path& folder,
                                                        const v1::ProjectSpec& spec_as_run,
                                                        bool overwrite);

  // The sizes of the CSV files, as a checkpoint records them.
  struct Sizes {
    std::uint64_t generations = 0;
    std::uint64_t individuals = 0;
    std::uint64_t species = 0;
  };
  // Reopens a folder written before, cut back to `sizes` (a checkpoint's, taken after
  // generation `next_generation` - 1 was written): later rows, best/ files from
  // `next_generation` on and the final population are removed, so the generations redone are
  // written exactly once. DataLoss when a file is shorter than its recorded size.
  static StatusOr<std::unique_ptr<ResultsWriter>> Resume(const std::filesystem::path& folder,
                                                        const v1::ProjectSpec& spec_as_run,
                                                        Sizes sizes, int next_generation);

  // Appends a finished generation; the last one also becomes final_population.json.
  Status Write(const GenerationRecord& record, bool last);
  // The CSV files' sizes now (everything written is flushed).
  StatusOr<Sizes> CurrentSizes() const;
  // Everything written so far on disk (fsync of the files and folders), for a checkpoint.
  Status Sync() const;

  const std::filesystem::path& folder() const { return folder_; }

 private:
  explicit ResultsWriter(std::filesystem::path folder);

  std::filesystem::path folder_;
  std::ofstream generations_;
  std::ofstream individuals_;
  std::ofstream species_;
  // What this writer has written so far: the files must still be that long when it appends
  // (issue 12: a file truncated under a running project once ended in a NUL-filled gap).
  std::optional<Sizes> written_;
  std::map<int, std::uintmax_t> best_written_;  // best/gen_NNNN.json: its size when written
  Status CheckUntouched() const;
  Status Append(const GenerationRecord& record, bool last);
  void NoteWritten();
  int environments_ = 1;  // per-environment columns in individuals.csv when more than one
};

// The file in best/ that holds generation `generation`'s fittest individual: gen_NNNN.json.
std::string BestFileName(int generation);

// The record of one individual as evaluated (for best/ and the final population).
v1::IndividualRecord ToRecord(const Individual& individual, const IndividualResult& result,
                              int generation);

}  // namespace ero
