#include "server/core/server_core.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "common/rpc/task_codec.h"
#include "server/project/project_spec.h"

namespace ero {

StatusOr<std::unique_ptr<ServerCore>> ServerCore::Open(const std::filesystem::path& data_dir,
                                                       Scheduler::Options options) {
  std::unique_ptr<ServerCore> core(new ServerCore());
  ERO_ASSIGN_OR_RETURN(core->store_, ResultsStore::Open(data_dir));
  options.first_project_id = core->store_->LastProjectId() + 1;
  // A generation that cannot be saved (a full disk) pauses its project; resume saves it.
  options.pause_on_save_error = true;
  core->scheduler_ = std::make_unique<Scheduler>(std::move(options));
  core->Recover();
  return core;
}

void ServerCore::Recover() {
  ResultsStore::Recovery recovery = store_->Recover();
  for (const std::string& warning : recovery.warnings) spdlog::warn("{}", warning);
  for (const ResultsStore::Recovery::Broken& b : recovery.broken) {
    spdlog::error("project {}: {}; it is listed as failed, its files are kept", b.id, b.error);
    scheduler_->AddBroken(b.id, b.name, b.error, b.submitted_unix);
  }
  for (RestoredProject& p : recovery.projects) {
    const std::uint64_t id = p.id;
    const int generation = p.state ? p.state->evolution.generation : 0;
    const v1::ProjectState state = p.project_state;
    const std::size_t kept = p.partial_generation == generation ? p.partial.size() : 0;
    scheduler_->Restore(std::move(p));
    if (state == v1::PROJECT_RUNNING || state == v1::PROJECT_PAUSED) {
      spdlog::info("project {}: resumed at generation {}{}, {} of its results kept", id,
                   generation, state == v1::PROJECT_PAUSED ? " (paused)" : "", kept);
    }
  }
}

StatusOr<std::uint64_t> ServerCore::Submit(const v1::ProjectSpec& spec, double unix_now,
                                           std::string_view peer) {
  if (const std::string unknown = UnknownFieldPath(spec); !unknown.empty()) {
    return InvalidArgumentError(
        fmt::format("spec: unknown {} (a newer client? this server speaks protocol {})", unknown,
                    kProtocolVersion));
  }
  StatusOr<ProjectOptions> options = ProjectFromSpec(spec);
  if (!options.ok()) return options.status().WithPrefix("spec");
  const std::uint64_t id = scheduler_->ReserveProjectId();
  StatusOr<std::unique_ptr<ProjectSink>> sink =
      store_->Create(id, SpecFromProject(*options), unix_now);
  if (!sink.ok()) {
    spdlog::error("project {}: {}", id, sink.status().message());
    return InternalError(
        fmt::format("cannot store project {}: {}", id, sink.status().message()));
  }
  const std::string name = options->name;
  scheduler_->AddProject(*std::move(options), *std::move(sink), unix_now, id);
  spdlog::info("project {} '{}' submitted from {}", id, name, peer);
  return id;
}

StatusOr<v1::ProjectStatus> ServerCore::Pause(std::uint64_t project) {
  StatusOr<v1::ProjectStatus> s = scheduler_->Pause(project);
  if (s.ok()) spdlog::info("project {} paused", project);
  return s;
}

StatusOr<v1::ProjectStatus> ServerCore::Resume(std::uint64_t project) {
  StatusOr<v1::ProjectStatus> s = scheduler_->Resume(project);
  if (s.ok()) spdlog::info("project {} resumed", project);
  return s;
}

StatusOr<v1::ProjectStatus> ServerCore::Remove(std::uint64_t project) {
  StatusOr<v1::ProjectStatus> s = scheduler_->Remove(project);
  if (!s.ok()) return s;
  if (Status deleted = store_->Delete(project); !deleted.ok()) {
    spdlog::error("project {}: {}", project, deleted.message());
  }
  spdlog::info("project {} removed", project);
  return s;
}

StatusOr<std::vector<std::pair<std::string, std::string>>> ServerCore::Snapshot(
    std::uint64_t project) {
  return store_->Snapshot(project);
}

}  // namespace ero
