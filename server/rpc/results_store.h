// The server's results folders: one per project under `data_dir/projects/<id>/`, the same
// folder `ero run` writes (project/results_writer.h), downloaded file by file. A download
// and the writing of a generation never interleave, so a download holds whole generations.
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

#include "ero/v1/spec.pb.h"
#include "scheduler/scheduler.h"
#include "status/status.h"

namespace ero {

class ResultsStore {
 public:
  // Creates `data_dir/projects` if needed. FailedPrecondition when it cannot.
  static StatusOr<std::unique_ptr<ResultsStore>> Open(const std::filesystem::path& data_dir);

  // The largest project id found in the folder (0 for none): new ids continue after it.
  std::uint64_t LastProjectId() const { return last_id_; }

  // A new project's folder, with its spec as run; the sink writes its generations there.
  StatusOr<std::unique_ptr<ProjectSink>> Create(std::uint64_t project,
                                                const v1::ProjectSpec& spec_as_run);
  // Every file of the project's folder, relative path and contents, in path order.
  StatusOr<std::vector<std::pair<std::string, std::string>>> Snapshot(std::uint64_t project);
  // Deletes the project's folder.
  Status Delete(std::uint64_t project);

  std::filesystem::path FolderOf(std::uint64_t project) const;

 private:
  struct Folder;
  class Sink;
  explicit ResultsStore(std::filesystem::path root) : root_(std::move(root)) {}

  std::filesystem::path root_;
  std::uint64_t last_id_ = 0;
  std::mutex mutex_;
  std::map<std::uint64_t, std::shared_ptr<Folder>> folders_;
};

}  // namespace ero
