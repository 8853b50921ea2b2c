#include "server/core/stored_project.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <optional>
#include <utility>

#include "common/evaluation/evaluation_result.h"
#include "common/rpc/project_state.h"
#include "server/core/checkpoint_codec.h"
#include "server/project/project_checkpoint.h"
#include "server/project/project_spec.h"
#include "server/project/results_writer.h"
#include "server/project/robustness_file.h"

namespace ero {

namespace fs = std::filesystem;

namespace {

class StoredSink : public ProjectSink {
 public:
  StoredSink(std::shared_ptr<StoredFolder> folder, std::unique_ptr<ResultsWriter> writer,
             std::unique_ptr<RobustnessFile> robustness, int finished)
      : folder_(std::move(folder)),
        writer_(std::move(writer)),
        robustness_(std::move(robustness)),
        finished_(finished) {}

  Status OnCheck(const CheckReport& report) override {
    if (report.alarm && !report.repeated) {
      spdlog::info("{}: alarm: generation {}'s best (id {}) keeps {:.0f} % of its fitness at {} "
                   "ODE steps per step ({:.6g} of {:.6g})",
                   folder_->label, report.generation, report.id, 100.0 * KeptShare(report),
                   report.substeps, report.robust_fitness, report.fitness);
    } else if (!report.checked) {
      spdlog::warn("{}: generation {}'s best could not be checked: {}", folder_->label,
                   report.generation, report.error);
    }
    std::lock_guard lock(folder_->mutex);
    if (!robustness_) return Status::Ok();
    Status written = robustness_->Write(report);
    if (!written.ok()) spdlog::error("{}: {}", folder_->label, written.message());
    return written;
  }

  std::vector<CheckRequest> UncheckedGenerations() override {
    std::lock_guard lock(folder_->mutex);
    if (!robustness_) return {};
    StatusOr<std::vector<CheckRequest>> unchecked = robustness_->Unchecked(finished_);
    if (!unchecked.ok()) {
      spdlog::error("{}: the checks cut off by the last stop cannot be made again: {}",
                    folder_->label, unchecked.status().message());
      return {};
    }
    return *std::move(unchecked);
  }

  Status OnGeneration(const GenerationRecord& record, bool last, double) override {
    std::lock_guard lock(folder_->mutex);
    if (!writer_) return FailedPreconditionError("the project's results folder is closed");
    return writer_->Write(record, last);
  }

  Status OnCheckpoint(const Project& project, const ProjectProgress& progress) override {
    ERO_ASSIGN_OR_RETURN(CheckpointWrite write, PrepareCheckpoint(project, progress));
    return write();
  }

  // The checkpoint's state copied now; encoded and written (the rows synced, then the database)
  // when the scheduler says, while the next generation is evaluated.
  StatusOr<CheckpointWrite> PrepareCheckpoint(const Project& project,
                                              const ProjectProgress& progress) override {
    struct Made {
      ProjectState state;
      ProjectProgress progress;
      std::optional<v1::ProjectCheckpoint> checkpoint;  // encoded at the first writing
    };
    auto made = std::make_shared<Made>(Made{project.State(), progress, std::nullopt});
    // The generation just finished: the one before the project's current one, or its last.
    const int generation =
        project.finished() ? project.options().generations - 1 : project.generation() - 1;
    return CheckpointWrite([this, made, generation] {
      if (!made->checkpoint) {
        made->checkpoint = CheckpointOf(made->state, made->progress);
        made->state = {};  // (kept encoded for a writing again)
      }
      return Write(*made->checkpoint, generation);
    });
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
      spdlog::error("{}: the results of generation {} so far could not be saved: {}",
                    folder_->label, generation, saved.message());
    }
  }

  void OnStateChange(v1::ProjectState state, const std::string& error) override {
    if (!error.empty()) spdlog::error("{}: {}", folder_->label, error);
    std::lock_guard lock(folder_->db_mutex);
    if (!folder_->db) return;
    if (const Status saved = folder_->db->SetState(state, error); !saved.ok()) {
      // The state in memory holds; after a restart the project is in the state last saved.
      spdlog::error("{}: its state ({}) could not be saved: {}", folder_->label,
                    ProjectStateName(state), saved.message());
    }
  }

 private:
  // Called again with the same checkpoint after a failure, it writes the same.
  Status Write(v1::ProjectCheckpoint& checkpoint, int generation) {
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
    std::lock_guard lock(folder_->db_mutex);
    if (!folder_->db) return Status::Ok();  // removed meanwhile
    return folder_->db->SaveCheckpoint(generation, checkpoint);
  }

  std::shared_ptr<StoredFolder> folder_;
  std::unique_ptr<ResultsWriter> writer_;  // none for a project that is done
  std::unique_ptr<RobustnessFile> robustness_;  // none when its spec checks no best
  int finished_ = 0;  // generations finished when it was made (restored)
};

// The robustness file of a new run, when its spec checks its bests.
StatusOr<std::unique_ptr<RobustnessFile>> NewRobustness(const fs::path& folder,
                                                        const v1::ProjectSpec& spec) {
  if (spec.evaluation().check().substeps() <= 0) return std::unique_ptr<RobustnessFile>();
  return RobustnessFile::Create(folder);
}

// Where a project goes on from: the newest checkpoint that the project and its results folder
// can go on from, or an older one when the newest does not fit (a results file shorter than it
// recorded, after a crash of the machine).
struct Resumption {
  bool from_checkpoint = false;
  int finished = 0;  // generations finished by then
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
      r.unusable.push_back(
          fmt::format("checkpoint of generation {}: {}", generation, state.status().message()));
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
        r.unusable.push_back(
            fmt::format("checkpoint of generation {}: {}", generation, resumed.status().message()));
        continue;
      }
      r.writer = *std::move(resumed);
    }
    restored.state = *std::move(state);
    restored.progress = ProgressOf(c);
    r.from_checkpoint = true;
    r.finished = generation + 1;
    break;
  }
  return r;
}

std::string JoinAll(const std::vector<std::string>& parts) {
  std::string all;
  for (const std::string& p : parts) all += (all.empty() ? "" : "; ") + p;
  return all;
}

}  // namespace

StatusOr<std::unique_ptr<ProjectSink>> CreateStored(const std::shared_ptr<StoredFolder>& folder,
                                                    const v1::ProjectSpec& spec_as_run,
                                                    double submitted_unix) {
  ERO_ASSIGN_OR_RETURN(folder->db, StateDb::Create(folder->database, spec_as_run, submitted_unix));
  StatusOr<std::unique_ptr<ResultsWriter>> writer =
      ResultsWriter::Create(folder->path, spec_as_run, /*overwrite=*/true);
  if (!writer.ok()) {
    // Refused: nothing of it may come back at the next start.
    folder->db.reset();
    StateDb::Remove(folder->database);
    return writer.status();
  }
  StatusOr<std::unique_ptr<RobustnessFile>> robustness = NewRobustness(folder->path, spec_as_run);
  if (!robustness.ok()) {
    folder->db.reset();
    StateDb::Remove(folder->database);
    return robustness.status();
  }
  return std::unique_ptr<ProjectSink>(
      new StoredSink(folder, *std::move(writer), *std::move(robustness), 0));
}

StoredRecovery RecoverStored(std::uint64_t id, const std::shared_ptr<StoredFolder>& folder) {
  StoredRecovery out;
  StatusOr<std::unique_ptr<StateDb>> db = StateDb::Open(folder->database);
  if (!db.ok()) {
    out.error = fmt::format("state database damaged: {}", db.status().message());
    return out;
  }
  const v1::ProjectSpec spec = (*db)->spec();
  out.name = spec.name();
  out.submitted_unix = (*db)->submitted_unix();
  if ((*db)->state() == v1::PROJECT_REMOVED) {
    out.kind = StoredRecovery::Kind::kRemoved;
    return out;
  }
  StatusOr<ProjectOptions> options = ProjectFromSpec(spec);
  if (!options.ok()) {
    out.error = fmt::format("the stored spec is no longer valid: {}", options.status().message());
    return out;
  }
  StatusOr<StateDb::Usable> usable = (*db)->UsableCheckpoints();
  if (!usable.ok()) {
    out.error = std::string(usable.status().message());
    return out;
  }
  for (const std::string& d : usable->damage) out.warnings.push_back(d + " (skipped)");
  RestoredProject& restored = out.project;
  restored.id = id;
  restored.project_state = (*db)->state();
  restored.error = (*db)->error();
  restored.submitted_unix = out.submitted_unix;
  Resumption resumption = ResumeFromNewest(*usable, *options, spec, folder->path, restored);
  if (!resumption.from_checkpoint && !resumption.unusable.empty()) {
    out.error = "no checkpoint fits: " + JoinAll(resumption.unusable);
    return out;
  }
  for (const std::string& u : resumption.unusable) out.warnings.push_back(u + " (skipped)");
  if (!resumption.from_checkpoint && restored.project_state != v1::PROJECT_FAILED) {
    // No generation had finished: it starts again from its seed.
    StatusOr<std::unique_ptr<ResultsWriter>> fresh =
        ResultsWriter::Create(folder->path, spec, /*overwrite=*/true);
    if (!fresh.ok()) {
      out.error = std::string(fresh.status().message());
      return out;
    }
    resumption.writer = *std::move(fresh);
  }
  StatusOr<std::unique_ptr<RobustnessFile>> robustness =
      resumption.from_checkpoint ? RobustnessFile::Resume(folder->path, resumption.finished)
      : restored.project_state != v1::PROJECT_FAILED ? NewRobustness(folder->path, spec)
                                                     : std::unique_ptr<RobustnessFile>();
  if (!robustness.ok()) {
    out.error = std::string(robustness.status().message());
    return out;
  }
  std::string partial_damage;
  if (const auto partial = (*db)->LoadPartial(&partial_damage)) {
    restored.partial_generation = static_cast<int>(partial->generation());
    for (const v1::PartialGeneration::Result& r : partial->results()) {
      restored.partial.push_back({static_cast<int>(r.individual()),
                                  static_cast<int>(r.environment()), FromProto(r.result())});
    }
  }
  if (!partial_damage.empty()) out.warnings.push_back(partial_damage);
  folder->db = *std::move(db);
  restored.options = *std::move(options);
  restored.sink = std::unique_ptr<ProjectSink>(new StoredSink(
      folder, std::move(resumption.writer), *std::move(robustness), resumption.finished));
  out.kind = StoredRecovery::Kind::kRestored;
  return out;
}

}  // namespace ero
