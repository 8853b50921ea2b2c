// One project's state on the server's disk: `data_dir/state/<id>.db`, an SQLite database in
// WAL mode holding the spec as run, the project's state (running, paused, ...) and its last
// checkpoints (docs/reliability.md). One file per project, so that damage to one never costs
// another its state. A checkpoint is written in one transaction and carries a digest of its
// bytes: a torn or altered one is found and the one before it used.
//
// Not thread-safe: one thread at a time per StateDb.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/status/status.h"
#include "ero/v1/checkpoint.pb.h"
#include "ero/v1/service.pb.h"
#include "ero/v1/spec.pb.h"

struct sqlite3;

namespace ero {

class StateDb {
 public:
  // How many checkpoints are kept (the newest first); the older ones are deleted.
  static constexpr int kKept = 3;

  // A new database for a project just submitted. FailedPrecondition when it cannot be made.
  static StatusOr<std::unique_ptr<StateDb>> Create(const std::filesystem::path& path,
                                                  const v1::ProjectSpec& spec_as_run,
                                                  double submitted_unix);
  // An existing one. DataLoss, naming the file and the problem, when it is not a readable
  // state database (truncated, overwritten, not SQLite).
  static StatusOr<std::unique_ptr<StateDb>> Open(const std::filesystem::path& path);
  // Deletes a database with its WAL files.
  static void Remove(const std::filesystem::path& path);
  ~StateDb();
  StateDb(const StateDb&) = delete;
  StateDb& operator=(const StateDb&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const v1::ProjectSpec& spec() const { return spec_; }
  double submitted_unix() const { return submitted_unix_; }
  v1::ProjectState state() const { return state_; }
  const std::string& error() const { return error_; }

  Status SetState(v1::ProjectState state, const std::string& error = "");
  // Stores the checkpoint taken after `generation`, atomically, and drops all but the newest
  // kKept.
  Status SaveCheckpoint(int generation, const v1::ProjectCheckpoint& checkpoint);

  // The current generation's results at a stop; replaced by the next SavePartial and dropped
  // by the next SaveCheckpoint.
  Status SavePartial(const v1::PartialGeneration& partial);
  // None when there is none, or when it does not read back whole (then `damage` says so).
  std::optional<v1::PartialGeneration> LoadPartial(std::string* damage) const;

  struct Usable {
    std::vector<std::pair<int, v1::ProjectCheckpoint>> checkpoints;  // newest first
    std::vector<std::string> damage;
  };
  // Every checkpoint whose bytes match their digest and parse, newest first (to fall back on
  // when the newest does not fit the results folder); those that do not are named in `damage`.
  // DataLoss when there are some and none is usable, or the table cannot be read.
  StatusOr<Usable> UsableCheckpoints() const;

 private:
  StateDb(std::filesystem::path path, sqlite3* db) : path_(std::move(path)), db_(db) {}
  Status Exec(const std::string& sql) const;
  Status Commit();
  // Rolls back the transaction open after `cause`; returns `cause`, saying so when rolling back
  // failed too.
  Status RollBack(Status cause);
  Status Put(const std::string& key, const std::string& value);
  StatusOr<std::optional<std::string>> Get(const std::string& key) const;
  Status Load();

  std::filesystem::path path_;
  sqlite3* db_ = nullptr;
  v1::ProjectSpec spec_;
  double submitted_unix_ = 0.0;
  v1::ProjectState state_ = v1::PROJECT_RUNNING;
  std::string error_;
};

// FNV-1a, 64 bits: the digest of a checkpoint's bytes.
std::uint64_t Digest(const std::string& bytes);

}  // namespace ero
