#include "server/state/state_db.h"

#include <sqlite3.h>

#include <fmt/format.h>

namespace ero {
namespace {

// Keys of the meta table.
constexpr const char* kFormatKey = "format";
constexpr const char* kSpecKey = "spec";
constexpr const char* kStateKey = "state";
constexpr const char* kErrorKey = "error";
constexpr const char* kSubmittedKey = "submitted_unix";
constexpr const char* kFormat = "ero-state-1";

// A prepared statement, finalized on every path.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) { rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr); }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  bool ok() const { return rc_ == SQLITE_OK; }
  sqlite3_stmt* get() const { return stmt_; }

 private:
  sqlite3_stmt* stmt_ = nullptr;
  int rc_ = SQLITE_ERROR;
};

std::string Blob(sqlite3_stmt* stmt, int column) {
  const void* data = sqlite3_column_blob(stmt, column);
  const int size = sqlite3_column_bytes(stmt, column);
  return data ? std::string(static_cast<const char*>(data), static_cast<std::size_t>(size))
              : std::string();
}

}  // namespace

std::uint64_t Digest(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

StateDb::~StateDb() { sqlite3_close(db_); }

void StateDb::Remove(const std::filesystem::path& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + suffix, ec);
}

Status StateDb::Exec(const std::string& sql) const {
  char* message = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &message) != SQLITE_OK) {
    const std::string text = message ? message : sqlite3_errmsg(db_);
    sqlite3_free(message);
    return DataLossError(fmt::format("{}: {}", path_.string(), text));
  }
  return Status::Ok();
}

Status StateDb::Put(const std::string& key, const std::string& value) {
  Statement put(db_, "INSERT OR REPLACE INTO meta(key, value) VALUES(?, ?)");
  if (!put.ok()) return DataLossError(fmt::format("{}: {}", path_.string(), sqlite3_errmsg(db_)));
  sqlite3_bind_text(put.get(), 1, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_blob(put.get(), 2, value.data(), static_cast<int>(value.size()), SQLITE_TRANSIENT);
  if (sqlite3_step(put.get()) != SQLITE_DONE) {
    return DataLossError(fmt::format("{}: writing {}: {}", path_.string(), key, sqlite3_errmsg(db_)));
  }
  return Status::Ok();
}

StatusOr<std::optional<std::string>> StateDb::Get(const std::string& key) const {
  Statement get(db_, "SELECT value FROM meta WHERE key = ?");
  if (!get.ok()) return DataLossError(fmt::format("{}: {}", path_.string(), sqlite3_errmsg(db_)));
  sqlite3_bind_text(get.get(), 1, key.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(get.get());
  if (rc == SQLITE_DONE) return std::optional<std::string>();
  if (rc != SQLITE_ROW) {
    return DataLossError(fmt::format("{}: reading {}: {}", path_.string(), key, sqlite3_errmsg(db_)));
  }
  return std::optional<std::string>(Blob(get.get(), 0));
}

namespace {

StatusOr<sqlite3*> OpenFile(const std::filesystem::path& path, int flags) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    sqlite3_close(db);
    return DataLossError(fmt::format("{}: {}", path.string(), message));
  }
  sqlite3_busy_timeout(db, 5000);
  return db;
}

}  // namespace

StatusOr<std::unique_ptr<StateDb>> StateDb::Create(const std::filesystem::path& path,
                                                   const v1::ProjectSpec& spec_as_run,
                                                   double submitted_unix) {
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  Remove(path);
  StatusOr<sqlite3*> db = OpenFile(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  if (!db.ok()) return FailedPreconditionError(std::string(db.status().message()));
  std::unique_ptr<StateDb> state(new StateDb(path, *db));
  Status made = state->Exec(
      "PRAGMA journal_mode=WAL; PRAGMA synchronous=FULL;"
      "CREATE TABLE meta(key TEXT PRIMARY KEY, value BLOB NOT NULL);"
      "CREATE TABLE checkpoints(generation INTEGER PRIMARY KEY, data BLOB NOT NULL,"
      "                         digest INTEGER NOT NULL);"
      "CREATE TABLE partial(id INTEGER PRIMARY KEY CHECK (id = 1), data BLOB NOT NULL,"
      "                     digest INTEGER NOT NULL);");
  if (made.ok()) made = state->Exec("BEGIN");
  if (made.ok()) made = state->Put(kFormatKey, kFormat);
  if (made.ok()) made = state->Put(kSpecKey, spec_as_run.SerializeAsString());
  if (made.ok()) made = state->Put(kStateKey, std::to_string(v1::PROJECT_RUNNING));
  if (made.ok()) made = state->Put(kErrorKey, "");
  if (made.ok()) made = state->Put(kSubmittedKey, fmt::format("{:.17g}", submitted_unix));
  if (made.ok()) made = state->Commit();
  if (!made.ok()) return FailedPreconditionError(std::string(made.message()));
  state->spec_ = spec_as_run;
  state->submitted_unix_ = submitted_unix;
  return state;
}

StatusOr<std::unique_ptr<StateDb>> StateDb::Open(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return DataLossError(fmt::format("{}: no such file", path.string()));
  }
  StatusOr<sqlite3*> db = OpenFile(path, SQLITE_OPEN_READWRITE);
  if (!db.ok()) return db.status();
  std::unique_ptr<StateDb> state(new StateDb(path, *db));
  ERO_RETURN_IF_ERROR(state->Exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=FULL;"));
  ERO_RETURN_IF_ERROR(state->Load());
  return state;
}

Status StateDb::Load() {
  const StatusOr<std::optional<std::string>> format = Get(kFormatKey);
  if (!format.ok()) return format.status();
  if (!*format || **format != kFormat) {
    return DataLossError(fmt::format("{}: not an ERO state database (format {})", path_.string(),
                                     *format ? **format : "missing"));
  }
  const StatusOr<std::optional<std::string>> spec = Get(kSpecKey);
  if (!spec.ok()) return spec.status();
  if (!*spec || !spec_.ParseFromString(**spec)) {
    return DataLossError(fmt::format("{}: the project's spec is missing or damaged", path_.string()));
  }
  const StatusOr<std::optional<std::string>> state = Get(kStateKey);
  if (!state.ok()) return state.status();
  const int value = *state ? std::atoi((*state)->c_str()) : -1;
  if (!v1::ProjectState_IsValid(value) || value == v1::PROJECT_STATE_UNSPECIFIED) {
    return DataLossError(fmt::format("{}: the project's state is missing or damaged", path_.string()));
  }
  state_ = static_cast<v1::ProjectState>(value);
  const StatusOr<std::optional<std::string>> error = Get(kErrorKey);
  if (!error.ok()) return error.status();
  error_ = *error ? **error : "";
  const StatusOr<std::optional<std::string>> submitted = Get(kSubmittedKey);
  if (!submitted.ok()) return submitted.status();
  submitted_unix_ = *submitted ? std::atof((*submitted)->c_str()) : 0.0;
  return Status::Ok();
}

Status StateDb::SetState(v1::ProjectState state, const std::string& error) {
  ERO_RETURN_IF_ERROR(Exec("BEGIN"));
  Status put = Put(kStateKey, std::to_string(state));
  if (put.ok()) put = Put(kErrorKey, error);
  if (!put.ok()) return RollBack(std::move(put));
  ERO_RETURN_IF_ERROR(Commit());
  state_ = state;
  error_ = error;
  return Status::Ok();
}

Status StateDb::SaveCheckpoint(int generation, const v1::ProjectCheckpoint& checkpoint) {
  const std::string bytes = checkpoint.SerializeAsString();
  ERO_RETURN_IF_ERROR(Exec("BEGIN"));
  Status saved = Status::Ok();
  {
    Statement put(db_, "INSERT OR REPLACE INTO checkpoints(generation, data, digest) VALUES(?, ?, ?)");
    if (!put.ok()) {
      saved = DataLossError(fmt::format("{}: {}", path_.string(), sqlite3_errmsg(db_)));
    } else {
      sqlite3_bind_int(put.get(), 1, generation);
      sqlite3_bind_blob(put.get(), 2, bytes.data(), static_cast<int>(bytes.size()), SQLITE_TRANSIENT);
      sqlite3_bind_int64(put.get(), 3, static_cast<sqlite3_int64>(Digest(bytes)));
      if (sqlite3_step(put.get()) != SQLITE_DONE) {
        saved = DataLossError(fmt::format("{}: writing the checkpoint of generation {}: {}",
                                          path_.string(), generation, sqlite3_errmsg(db_)));
      }
    }
  }
  if (saved.ok()) saved = Exec("DELETE FROM partial");
  if (saved.ok()) {
    saved = Exec(fmt::format(
        "DELETE FROM checkpoints WHERE generation NOT IN "
        "(SELECT generation FROM checkpoints ORDER BY generation DESC LIMIT {})", kKept));
  }
  if (!saved.ok()) return RollBack(std::move(saved));
  return Commit();
}

Status StateDb::RollBack(Status cause) {
  const Status rolled = Exec("ROLLBACK");
  if (rolled.ok()) return cause;
  return Status(cause.code(),
                fmt::format("{}; rolling back failed too: {}", cause.message(), rolled.message()));
}

Status StateDb::Commit() {
  Status committed = Exec("COMMIT");
  // A COMMIT that failed may leave the transaction open; the next BEGIN would fail forever.
  if (!committed.ok() && sqlite3_get_autocommit(db_) == 0) return RollBack(std::move(committed));
  return committed;
}

Status StateDb::SavePartial(const v1::PartialGeneration& partial) {
  const std::string bytes = partial.SerializeAsString();
  Statement put(db_, "INSERT OR REPLACE INTO partial(id, data, digest) VALUES(1, ?, ?)");
  if (!put.ok()) return DataLossError(fmt::format("{}: {}", path_.string(), sqlite3_errmsg(db_)));
  sqlite3_bind_blob(put.get(), 1, bytes.data(), static_cast<int>(bytes.size()), SQLITE_TRANSIENT);
  sqlite3_bind_int64(put.get(), 2, static_cast<sqlite3_int64>(Digest(bytes)));
  if (sqlite3_step(put.get()) != SQLITE_DONE) {
    return DataLossError(fmt::format("{}: writing the partial generation: {}", path_.string(),
                                     sqlite3_errmsg(db_)));
  }
  return Status::Ok();
}

std::optional<v1::PartialGeneration> StateDb::LoadPartial(std::string* damage) const {
  Statement get(db_, "SELECT data, digest FROM partial WHERE id = 1");
  if (!get.ok() || sqlite3_step(get.get()) != SQLITE_ROW) return std::nullopt;
  const std::string bytes = Blob(get.get(), 0);
  const auto digest = static_cast<std::uint64_t>(sqlite3_column_int64(get.get(), 1));
  v1::PartialGeneration partial;
  if (Digest(bytes) != digest || !partial.ParseFromString(bytes)) {
    if (damage) *damage = "the results saved at the last stop are damaged; they are evaluated again";
    return std::nullopt;
  }
  return partial;
}

StatusOr<StateDb::Usable> StateDb::UsableCheckpoints() const {
  Statement list(db_, "SELECT generation, data, digest FROM checkpoints ORDER BY generation DESC");
  if (!list.ok()) {
    return DataLossError(fmt::format("{}: the checkpoints cannot be read: {}", path_.string(),
                                     sqlite3_errmsg(db_)));
  }
  Usable usable;
  int rc = SQLITE_ROW;
  while ((rc = sqlite3_step(list.get())) == SQLITE_ROW) {
    const int generation = sqlite3_column_int(list.get(), 0);
    const std::string bytes = Blob(list.get(), 1);
    const auto digest = static_cast<std::uint64_t>(sqlite3_column_int64(list.get(), 2));
    v1::ProjectCheckpoint checkpoint;
    if (Digest(bytes) != digest) {
      usable.damage.push_back(fmt::format(
          "checkpoint of generation {}: its bytes do not match their digest", generation));
    } else if (!checkpoint.ParseFromString(bytes) || checkpoint.format() != 1) {
      usable.damage.push_back(fmt::format("checkpoint of generation {}: unreadable", generation));
    } else {
      usable.checkpoints.emplace_back(generation, std::move(checkpoint));
    }
  }
  if (rc != SQLITE_DONE) {
    usable.damage.push_back(fmt::format("reading the checkpoints stopped: {}", sqlite3_errmsg(db_)));
  }
  if (usable.checkpoints.empty() && !usable.damage.empty()) {
    std::string all;
    for (const std::string& d : usable.damage) all += (all.empty() ? "" : "; ") + d;
    return DataLossError(fmt::format("{}: no usable checkpoint: {}", path_.string(), all));
  }
  return usable;
}

}  // namespace ero
