#include "server/core/results_store.h"

#include <algorithm>
#include <system_error>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "common/evaluation/evaluation_result.h"
#include "common/io/file.h"
#include "common/rpc/project_state.h"
#include "common/spec/spec_text.h"
#include "server/core/checkpoint_codec.h"
#include "server/project/project_checkpoint.h"
#include "server/project/project_spec.h"
#include "server/project/results_writer.h"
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

// One project's folder and the lock that keeps a download and a generation's writes apart;
// and its state database, whose lock keeps checkpoints and state changes apart.
struct ResultsStore::Folder {
  fs::path path;
  std::mutex mutex;
  std::unique_ptr<StateDb> db;
  std::mutex db_mutex;
};

class ResultsStore::Sink : public ProjectSink {
 public:
  Sink(std::shared_ptr<Folder> folder, std::unique_ptr<ResultsWriter> writer)
      : folder_(std::move(folder)), writer_(std::move(writer)) {}

  Status OnGeneration(const GenerationRecord& record, bool last, double) override {
    std::lock_guard lock(folder_->mutex);
    if (!writer_) return FailedPreconditionError("the project's results folder is closed");
    return writer_->Write(record, last);
  }

  Status OnCheckpoint(const Project& project, const ProjectProgress& progress) override {
    v1::ProjectCheckpoint checkpoint = CheckpointOf(project.State(), progress);
    {
      std::lock_guard lock(folder_->mutex);
      if (!writer_) return FailedPreconditionError("the project's results folder is closed");
      // On disk before the checkpoint that records them.
      ERO_RETURN_IF_ERROR(writer_->Sync());
      ERO_ASSIGN_OR_RETURN(const ResultsWriter::Sizes sizes, writer_->CurrentSizes());
      checkpoint.set_generations_bytes(sizes.generations);
      checkpoint.set_individuals_bytes(sizes.individuals);
      checkpoint.set_species_bytes(sizes.species);
    }
    // The generation just finished: the one before the project's current one, or its last.
    const int generation = project.finished() ? project.options().generations - 1
                                              : project.generation() - 1;
    std::lock_guard lock(folder_->db_mutex);
    if (!folder_->db) return Status::Ok();  // removed meanwhile
    return folder_->db->SaveCheckpoint(generation, checkpoint);
  }

  void OnStop(int generation, const std::vector<Project::Recorded>& results) override {
    v1::PartialGeneration partial;
    partial.set_generation(static_cast<std::uint32_t>(generation));
    for (const Project::Recorded& r : results) {
      v1::PartialGeneration::Result& out = *partial.add_results();
      out.set_individual(static_cast<std::uint32_t>(r.individual));
      out.set_environment(static_cast<std::uint32_t>(r.environment));
      *out.mutable_result() = ToProto(r.result);
    }
    std::lock_guard lock(folder_->db_mutex);
    if (!folder_->db) return;
    if (const Status saved = folder_->db->SavePartial(partial); !saved.ok()) {
      // Lost only the results of the generation in progress: they are evaluated again.
      spdlog::error("project {}: the results of generation {} so far could not be saved: {}",
                    folder_->path.filename().string(), generation, saved.message());
    }
  }

  void OnStateChange(v1::ProjectState state, const std::string& error) override {
    if (!error.empty()) {
      spdlog::error("project {}: {}", folder_->path.filename().string(), error);
    }
    std::lock_guard lock(folder_->db_mutex);
    if (!folder_->db) return;
    if (const Status saved = folder_->db->SetState(state, error); !saved.ok()) {
      // The state in memory holds; after a restart the project is in the state last saved.
      spdlog::error("project {}: its state ({}) could not be saved: {}",
                    folder_->path.filename().string(), ProjectStateName(state), saved.message());
    }
  }

 private:
  std::shared_ptr<Folder> folder_;
  std::unique_ptr<ResultsWriter> writer_;
};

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
  auto folder = std::make_shared<Folder>();
  folder->path = FolderOf(project);
  StatusOr<std::unique_ptr<StateDb>> db =
      StateDb::Create(DatabaseOf(project), spec_as_run, submitted_unix);
  if (!db.ok()) return db.status();
  folder->db = *std::move(db);
  StatusOr<std::unique_ptr<ResultsWriter>> writer =
      ResultsWriter::Create(folder->path, spec_as_run, /*overwrite=*/true);
  if (!writer.ok()) {
    // Refused: nothing of it may come back at the next start.
    folder->db.reset();
    StateDb::Remove(DatabaseOf(project));
    return writer.status();
  }
  {
    std::lock_guard lock(mutex_);
    folders_[project] = folder;
  }
  return std::unique_ptr<ProjectSink>(new Sink(folder, *std::move(writer)));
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
  auto folder = std::make_shared<Folder>();
  folder->path = FolderOf(id);
  std::lock_guard lock(mutex_);
  folders_[id] = folder;  // its files stay downloadable and removable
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

namespace {

// Where a project goes on from: the newest checkpoint that the project and its results folder
// can go on from, or an older one when the newest does not fit (a results file shorter than it
// recorded, after a crash of the machine).
struct Resumption {
  bool from_checkpoint = false;
  std::unique_ptr<ResultsWriter> writer;  // none for a project that is done
  std::vector<std::string> unusable;      // checkpoints skipped, and why
};

Resumption ResumeFromNewest(const StateDb::Usable& usable, const ProjectOptions& options,
                            const v1::ProjectSpec& spec, const fs::path& folder,
                            RestoredProject& restored) {
  Resumption r;
  for (const auto& [generation, c] : usable.checkpoints) {
    StatusOr<ProjectState> state = FromProto(c.project(), options.evolution.neat.limits);
    if (!state.ok()) {
      r.unusable.push_back(fmt::format("checkpoint of generation {}: {}", generation,
                                       state.status().message()));
      continue;
    }
    const bool done = state->finished || restored.project_state == v1::PROJECT_FAILED ||
                      restored.project_state == v1::PROJECT_FINISHED;
    if (!done) {
      StatusOr<std::unique_ptr<ResultsWriter>> resumed = ResultsWriter::Resume(
          folder, spec,
          ResultsWriter::Sizes{c.generations_bytes(), c.individuals_bytes(), c.species_bytes()},
          generation + 1);
      if (!resumed.ok()) {
        r.unusable.push_back(fmt::format("checkpoint of generation {}: {}", generation,
                                         resumed.status().message()));
        continue;
      }
      r.writer = *std::move(resumed);
    }
    restored.state = *std::move(state);
    restored.progress = ProgressOf(c);
    r.from_checkpoint = true;
    break;
  }
  return r;
}

}  // namespace

void ResultsStore::RecoverProject(std::uint64_t id, Recovery& recovery) {
  StatusOr<std::unique_ptr<StateDb>> db = StateDb::Open(DatabaseOf(id));
  if (!db.ok()) {
    AddBroken(recovery, id, "?", fmt::format("state database damaged: {}", db.status().message()), 0.0);
    return;
  }
  const v1::ProjectSpec spec = (*db)->spec();
  const double submitted = (*db)->submitted_unix();
  if ((*db)->state() == v1::PROJECT_REMOVED) {
    // Removed before the last stop, deleting not finished: finish it.
    std::error_code ec;
    fs::remove_all(FolderOf(id), ec);
    db->reset();
    StateDb::Remove(DatabaseOf(id));
    recovery.warnings.push_back(fmt::format("project {}: removed; its leftovers deleted", id));
    return;
  }
  StatusOr<ProjectOptions> options = ProjectFromSpec(spec);
  if (!options.ok()) {
    AddBroken(recovery, id, spec.name(),
              fmt::format("the stored spec is no longer valid: {}", options.status().message()),
              submitted);
    return;
  }
  StatusOr<StateDb::Usable> usable = (*db)->UsableCheckpoints();
  if (!usable.ok()) {
    AddBroken(recovery, id, spec.name(), std::string(usable.status().message()), submitted);
    return;
  }
  for (const std::string& d : usable->damage) {
    recovery.warnings.push_back(fmt::format("project {}: {} (skipped)", id, d));
  }
  RestoredProject restored;
  restored.id = id;
  restored.project_state = (*db)->state();
  restored.error = (*db)->error();
  restored.submitted_unix = submitted;
  Resumption resumption = ResumeFromNewest(*usable, *options, spec, FolderOf(id), restored);
  if (!resumption.from_checkpoint && !resumption.unusable.empty()) {
    std::string all;
    for (const std::string& u : resumption.unusable) all += (all.empty() ? "" : "; ") + u;
    AddBroken(recovery, id, spec.name(), "no checkpoint fits: " + all, submitted);
    return;
  }
  for (const std::string& u : resumption.unusable) {
    recovery.warnings.push_back(fmt::format("project {}: {} (skipped)", id, u));
  }
  if (!resumption.from_checkpoint && restored.project_state != v1::PROJECT_FAILED) {
    // No generation had finished: it starts again from its seed.
    StatusOr<std::unique_ptr<ResultsWriter>> fresh =
        ResultsWriter::Create(FolderOf(id), spec, /*overwrite=*/true);
    if (!fresh.ok()) {
      AddBroken(recovery, id, spec.name(), std::string(fresh.status().message()), submitted);
      return;
    }
    resumption.writer = *std::move(fresh);
  }
  std::string partial_damage;
  if (const auto partial = (*db)->LoadPartial(&partial_damage)) {
    restored.partial_generation = static_cast<int>(partial->generation());
    for (const v1::PartialGeneration::Result& r : partial->results()) {
      restored.partial.push_back({static_cast<int>(r.individual()),
                                  static_cast<int>(r.environment()), FromProto(r.result())});
    }
  }
  if (!partial_damage.empty()) {
    recovery.warnings.push_back(fmt::format("project {}: {}", id, partial_damage));
  }
  auto folder = std::make_shared<Folder>();
  folder->path = FolderOf(id);
  folder->db = *std::move(db);
  {
    std::lock_guard lock(mutex_);
    folders_[id] = folder;
  }
  restored.options = *std::move(options);
  restored.sink = std::unique_ptr<ProjectSink>(new Sink(folder, std::move(resumption.writer)));
  recovery.projects.push_back(std::move(restored));
}

StatusOr<std::vector<std::pair<std::string, std::string>>> ResultsStore::Snapshot(
    std::uint64_t project) {
  std::shared_ptr<Folder> folder;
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
  std::shared_ptr<Folder> folder;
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
