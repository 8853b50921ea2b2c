// The server's disk: per project, the results folder `data_dir/projects/<id>/` (the same
// folder `ero run` writes, project/results_writer.h, downloaded file by file) and the state
// database `data_dir/state/<id>.db` (state/state_db.h) with its checkpoints. A download and
// the writing of a generation never interleave, so a download holds whole generations.
//
// Thread-safe.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "common/io/dir_lock.h"
#include "common/status/status.h"
#include "ero/v1/spec.pb.h"
#include "server/core/stored_project.h"
#include "server/scheduler/scheduler.h"

namespace ero {

class ResultsStore {
 public:
  // Creates `data_dir/projects` if needed. FailedPrecondition when it cannot.
  static StatusOr<std::unique_ptr<ResultsStore>> Open(const std::filesystem::path& data_dir);

  // The largest project id found in the folder (0 for none): new ids continue after it.
  std::uint64_t LastProjectId() const { return last_id_; }

  // A new project's folder and state database, with its spec as run; the sink writes its
  // generations and checkpoints there.
  StatusOr<std::unique_ptr<ProjectSink>> Create(std::uint64_t project,
                                                const v1::ProjectSpec& spec_as_run,
                                                double submitted_unix = 0.0);

  // What a start finds on disk.
  struct Recovery {
    std::vector<RestoredProject> projects;  // to give the scheduler
    struct Broken {
      std::uint64_t id = 0;
      std::string name;
      std::string error;
      double submitted_unix = 0.0;
    };
    std::vector<Broken> broken;         // state unreadable: listed as failed, files kept
    std::vector<std::string> warnings;  // damaged checkpoints skipped, leftovers removed
  };
  // Reads every project's state database: each resumes from its newest good checkpoint (its
  // results folder cut back to match), paused ones stay paused, removed ones are deleted.
  Recovery Recover();
  // Every file of the project's folder, relative path and contents, in path order.
  StatusOr<std::vector<std::pair<std::string, std::string>>> Snapshot(std::uint64_t project);
  // Marks the project removed in its state database, then deletes its folder and database.
  Status Delete(std::uint64_t project);

  std::filesystem::path FolderOf(std::uint64_t project) const;
  std::filesystem::path DatabaseOf(std::uint64_t project) const;

 private:
  // A project's folder and database, not yet opened.
  std::shared_ptr<StoredFolder> NewFolder(std::uint64_t project) const;
  // Recover's parts: results folders without a state database, one project's database, and a
  // project listed as failed with its files kept.
  void RecoverOrphans(const std::vector<std::uint64_t>& ids, Recovery& recovery);
  void RecoverProject(std::uint64_t id, Recovery& recovery);
  void AddBroken(Recovery& recovery, std::uint64_t id, const std::string& name,
                 const std::string& error, double submitted_unix);
  ResultsStore(std::filesystem::path root, std::filesystem::path state_root)
      : root_(std::move(root)), state_root_(std::move(state_root)) {}

  std::filesystem::path root_;
  std::filesystem::path state_root_;
  std::uint64_t last_id_ = 0;
  DirectoryLock lock_;  // the data dir is this server's alone (io/dir_lock.h)
  std::mutex mutex_;
  std::map<std::uint64_t, std::shared_ptr<StoredFolder>> folders_;
};

}  // namespace ero
