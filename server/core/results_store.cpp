#include "server/core/results_store.h"

#include <fmt/format.h>

#include <algorithm>
#include <system_error>

#include "common/io/file.h"
#include "common/spec/spec_text.h"
#include "server/state/state_db.h"

namespace ero {

namespace fs = std::filesystem;

namespace {

// A file name of digits: a project id.
std::optional<std::uint64_t> IdOf(const std::string& name) {
  if (name.empty() || name.size() >= 19 || !std::all_of(name.begin(), name.end(), ::isdigit)) {
    return std::nullopt;
  }
  return std::stoull(name);
}


}  // namespace

StatusOr<std::unique_ptr<ResultsStore>> ResultsStore::Open(const fs::path& data_dir) {
  std::error_code ec;
  const fs::path root = data_dir / "projects";
  const fs::path state_root = data_dir / "state";
  for (const fs::path& dir : {root, state_root}) {
    fs::create_directories(dir, ec);
    if (ec) {
      return FailedPreconditionError(fmt::format("--data-dir {}: cannot create {}: {}",
                                                 data_dir.string(), dir.string(), ec.message()));
    }
  }
  // Before anything is read: a second server on this data dir would resume the same projects
  // and hand out the same ids.
  ERO_ASSIGN_OR_RETURN(DirectoryLock lock,
                       DirectoryLock::Acquire(data_dir, "--data-dir " + data_dir.string()));
  std::unique_ptr<ResultsStore> store(new ResultsStore(root, state_root));
  store->lock_ = std::move(lock);
  for (const fs::path& dir : {root, state_root}) {
    for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
      const fs::path& path = entry.path();
      const auto id = IdOf(dir == root ? path.filename().string() : path.stem().string());
      if (id && (dir == root || path.extension() == ".db")) {
        store->last_id_ = std::max(store->last_id_, *id);
      }
    }
    if (ec) return FailedPreconditionError(fmt::format("{}: {}", dir.string(), ec.message()));
  }
  return store;
}

fs::path ResultsStore::FolderOf(std::uint64_t project) const {
  return root_ / std::to_string(project);
}

fs::path ResultsStore::DatabaseOf(std::uint64_t project) const {
  return state_root_ / (std::to_string(project) + ".db");
}

StatusOr<std::unique_ptr<ProjectSink>> ResultsStore::Create(std::uint64_t project,
                                                            const v1::ProjectSpec& spec_as_run,
                                                            double submitted_unix) {
  std::shared_ptr<StoredFolder> folder = NewFolder(project);
  ERO_ASSIGN_OR_RETURN(std::unique_ptr<ProjectSink> sink,
                       CreateStored(folder, spec_as_run, submitted_unix));
  std::lock_guard lock(mutex_);
  folders_[project] = folder;
  return sink;
}

std::shared_ptr<StoredFolder> ResultsStore::NewFolder(std::uint64_t project) const {
  auto folder = std::make_shared<StoredFolder>();
  folder->path = FolderOf(project);
  folder->database = DatabaseOf(project);
  folder->label = fmt::format("project {}", project);
  return folder;
}

ResultsStore::Recovery ResultsStore::Recover() {
  Recovery recovery;
  std::vector<std::uint64_t> ids;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(state_root_, ec)) {
    if (entry.path().extension() != ".db") continue;
    if (const auto id = IdOf(entry.path().stem().string())) ids.push_back(*id);
  }
  std::sort(ids.begin(), ids.end());
  RecoverOrphans(ids, recovery);
  for (const std::uint64_t id : ids) RecoverProject(id, recovery);
  return recovery;
}

void ResultsStore::AddBroken(Recovery& recovery, std::uint64_t id, const std::string& name,
                             const std::string& error, double submitted_unix) {
  recovery.broken.push_back(Recovery::Broken{id, name, error, submitted_unix});
  std::lock_guard lock(mutex_);
  folders_[id] = NewFolder(id);  // its files stay downloadable and removable
}

void ResultsStore::RecoverOrphans(const std::vector<std::uint64_t>& ids, Recovery& recovery) {
  // A results folder whose state database is gone (deleted, or lost with a disk) is damage to
  // report, not a project to forget: listed as failed, its files downloadable and removable.
  std::vector<std::uint64_t> orphans;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(root_, ec)) {
    const auto id = IdOf(entry.path().filename().string());
    if (id && entry.is_directory() && !std::binary_search(ids.begin(), ids.end(), *id)) {
      orphans.push_back(*id);
    }
  }
  std::sort(orphans.begin(), orphans.end());
  for (const std::uint64_t id : orphans) {
    std::string name = "?";
    if (const StatusOr<v1::ProjectSpec> spec = LoadSpecFile(FolderOf(id) / "spec.txtpb"); spec.ok()) {
      name = spec->name();
    }
    AddBroken(recovery, id, name,
              fmt::format("its state database ({}) is missing: the project cannot go on; its "
                          "results folder is kept (download it, or remove the project)",
                          DatabaseOf(id).string()),
              0.0);
  }
}

void ResultsStore::RecoverProject(std::uint64_t id, Recovery& recovery) {
  std::shared_ptr<StoredFolder> folder = NewFolder(id);
  StoredRecovery found = RecoverStored(id, folder);
  for (const std::string& w : found.warnings) {
    recovery.warnings.push_back(fmt::format("project {}: {}", id, w));
  }
  switch (found.kind) {
    case StoredRecovery::Kind::kRemoved: {
      // Removed before the last stop, deleting not finished: finish it.
      std::error_code ec;
      fs::remove_all(FolderOf(id), ec);
      folder->db.reset();
      StateDb::Remove(DatabaseOf(id));
      recovery.warnings.push_back(fmt::format("project {}: removed; its leftovers deleted", id));
      return;
    }
    case StoredRecovery::Kind::kBroken:
      AddBroken(recovery, id, found.name, found.error, found.submitted_unix);
      return;
    case StoredRecovery::Kind::kRestored:
      break;
  }
  {
    std::lock_guard lock(mutex_);
    folders_[id] = folder;
  }
  recovery.projects.push_back(std::move(found.project));
}

StatusOr<std::vector<std::pair<std::string, std::string>>> ResultsStore::Snapshot(
    std::uint64_t project) {
  std::shared_ptr<StoredFolder> folder;
  {
    std::lock_guard lock(mutex_);
    const auto it = folders_.find(project);
    if (it == folders_.end()) return NotFoundError(fmt::format("no results of project {}", project));
    folder = it->second;
  }
  std::lock_guard lock(folder->mutex);
  std::vector<std::pair<std::string, std::string>> files;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(folder->path, ec)) {
    if (!entry.is_regular_file()) continue;
    ERO_ASSIGN_OR_RETURN(std::string text, ReadTextFile(entry.path()));
    files.emplace_back(fs::relative(entry.path(), folder->path).generic_string(), std::move(text));
  }
  if (ec) return InternalError(fmt::format("{}: {}", folder->path.string(), ec.message()));
  std::sort(files.begin(), files.end());
  return files;
}

Status ResultsStore::Delete(std::uint64_t project) {
  std::shared_ptr<StoredFolder> folder;
  {
    std::lock_guard lock(mutex_);
    const auto it = folders_.find(project);
    if (it == folders_.end()) return Status::Ok();
    folder = it->second;
    folders_.erase(it);
  }
  Status marked = Status::Ok();
  {
    // Removed first, durably: a stop in the middle of deleting finishes the job at the next
    // start instead of bringing the project back.
    std::lock_guard lock(folder->db_mutex);
    if (folder->db) marked = folder->db->SetState(v1::PROJECT_REMOVED);
    folder->db.reset();
  }
  // Deleted even when it could not be marked: the database gone is removal too.
  std::lock_guard lock(folder->mutex);
  std::error_code ec;
  fs::remove_all(folder->path, ec);
  StateDb::Remove(DatabaseOf(project));
  if (ec) return InternalError(fmt::format("{}: {}", folder->path.string(), ec.message()));
  return marked;
}

}  // namespace ero
