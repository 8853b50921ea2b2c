// One project's results folder (project/results_writer.h) and state database
// (state/state_db.h), wherever they lie: a server keeps them under its data dir
// (results_store.h), `ero run` keeps the database inside the results folder while the run is
// unfinished (client/commands/local_run.h). Writing generations and checkpoints, and taking a
// project back from them, is the same code for both.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/status/status.h"
#include "ero/v1/spec.pb.h"
#include "server/scheduler/scheduler.h"
#include "server/state/state_db.h"

namespace ero {

// Shared by a project's sink and whoever else reads its folder (a download).
struct StoredFolder {
  std::filesystem::path path;      // the results folder
  std::filesystem::path database;  // its state database
  std::string label;               // for log lines: "project 3", or the folder
  std::mutex mutex;                // a download and a generation's writes never interleave
  std::unique_ptr<StateDb> db;     // none once removed
  std::mutex db_mutex;             // checkpoints and state changes, one at a time
};

// A new project: its state database, then its results folder with `spec_as_run` (an existing
// run in the folder is replaced). Refused: nothing of it is left. The sink writes every
// generation into the folder and checkpoints it into the database.
StatusOr<std::unique_ptr<ProjectSink>> CreateStored(const std::shared_ptr<StoredFolder>& folder,
                                                    const v1::ProjectSpec& spec_as_run,
                                                    double submitted_unix);

// What a project's state database gives back.
struct StoredRecovery {
  enum class Kind {
    kRestored,  // `project` to give the scheduler, its sink writing on
    kBroken,    // listed as failed with `error`, its files kept
    kRemoved,   // removed before the last stop: its files are to be deleted
  };
  Kind kind = Kind::kBroken;
  RestoredProject project;
  std::string name = "?";  // the spec's, when it could be read
  std::string error;
  double submitted_unix = 0.0;
  std::vector<std::string> warnings;  // damaged checkpoints skipped, a partial lost
};

// Reads the project's database (opening it into `folder->db`): it resumes from its newest
// checkpoint that fits its results folder (the folder cut back to match), or from its seed
// when no generation had finished.
StoredRecovery RecoverStored(std::uint64_t id, const std::shared_ptr<StoredFolder>& folder);

}  // namespace ero
