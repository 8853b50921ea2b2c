// The coordinating server's core, without its RPC layer: the scheduler (server/scheduler) and
// the results store on the data dir (results_store.h), and what the server does with them —
// projects recovered at the start, submitted, paused, resumed, removed, downloaded — with the
// server's log lines. The gRPC services (server/rpc) and the dashboard translate to and from it.
//
// Thread-safe.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/status/status.h"
#include "ero/v1/spec.pb.h"
#include "server/core/results_store.h"
#include "server/scheduler/scheduler.h"

namespace ero {

class ServerCore {
 public:
  // Opens the data dir (its lock held until destruction) and takes back every project on it:
  // each goes on from its last checkpoint (logged). `options.first_project_id` is set after the
  // data dir's last; a generation that cannot be saved pauses its project.
  static StatusOr<std::unique_ptr<ServerCore>> Open(const std::filesystem::path& data_dir,
                                                    Scheduler::Options options);

  // A new project from `spec`, submitted at `unix_now` from `peer` (for the log): InvalidArgument
  // naming the field for a bad spec, Internal when its folder cannot be made.
  StatusOr<std::uint64_t> Submit(const v1::ProjectSpec& spec, double unix_now,
                                 std::string_view peer);
  StatusOr<v1::ProjectStatus> Pause(std::uint64_t project);
  StatusOr<v1::ProjectStatus> Resume(std::uint64_t project);
  // Forgets the project, then deletes its folder and state database (a failure to delete is
  // logged; the next start finishes it).
  StatusOr<v1::ProjectStatus> Remove(std::uint64_t project);
  // Every file of the project's results folder, in path order.
  StatusOr<std::vector<std::pair<std::string, std::string>>> Snapshot(std::uint64_t project);

  Scheduler& scheduler() { return *scheduler_; }
  ResultsStore& store() { return *store_; }

 private:
  ServerCore() = default;
  // Gives the scheduler what the store found on disk.
  void Recover();

  std::unique_ptr<ResultsStore> store_;
  std::unique_ptr<Scheduler> scheduler_;
};

}  // namespace ero
