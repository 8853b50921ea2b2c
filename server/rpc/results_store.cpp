#include "rpc/results_store.h"

#include <algorithm>
#include <system_error>

#include <fmt/format.h>

#include "io/file.h"
#include "project/results_writer.h"

namespace ero {

namespace fs = std::filesystem;

// One project's folder and the lock that keeps a download and a generation's writes apart.
struct ResultsStore::Folder {
  fs::path path;
  std::mutex mutex;
};

class ResultsStore::Sink : public ProjectSink {
 public:
  Sink(std::shared_ptr<Folder> folder, std::unique_ptr<ResultsWriter> writer)
      : folder_(std::move(folder)), writer_(std::move(writer)) {}
  Status OnGeneration(const GenerationRecord& record, bool last, double) override {
    std::lock_guard lock(folder_->mutex);
    return writer_->Write(record, last);
  }

 private:
  std::shared_ptr<Folder> folder_;
  std::unique_ptr<ResultsWriter> writer_;
};

StatusOr<std::unique_ptr<ResultsStore>> ResultsStore::Open(const fs::path& data_dir) {
  std::error_code ec;
  const fs::path root = data_dir / "projects";
  fs::create_directories(root, ec);
  if (ec) {
    return FailedPreconditionError(
        fmt::format("--data-dir {}: cannot create {}: {}", data_dir.string(), root.string(),
                    ec.message()));
  }
  std::unique_ptr<ResultsStore> store(new ResultsStore(root));
  for (const fs::directory_entry& entry : fs::directory_iterator(root, ec)) {
    const std::string name = entry.path().filename().string();
    if (!name.empty() && std::all_of(name.begin(), name.end(), ::isdigit) && name.size() < 19) {
      store->last_id_ = std::max<std::uint64_t>(store->last_id_, std::stoull(name));
    }
  }
  if (ec) return FailedPreconditionError(fmt::format("{}: {}", root.string(), ec.message()));
  return store;
}

fs::path ResultsStore::FolderOf(std::uint64_t project) const {
  return root_ / std::to_string(project);
}

StatusOr<std::unique_ptr<ProjectSink>> ResultsStore::Create(std::uint64_t project,
                                                            const v1::ProjectSpec& spec_as_run) {
  auto folder = std::make_shared<Folder>();
  folder->path = FolderOf(project);
  StatusOr<std::unique_ptr<ResultsWriter>> writer =
      ResultsWriter::Create(folder->path, spec_as_run, /*overwrite=*/true);
  if (!writer.ok()) return writer.status();
  {
    std::lock_guard lock(mutex_);
    folders_[project] = folder;
  }
  return std::unique_ptr<ProjectSink>(new Sink(folder, *std::move(writer)));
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
    StatusOr<std::string> text = ReadTextFile(entry.path());
    if (!text.ok()) return text.status();
    files.emplace_back(fs::relative(entry.path(), folder->path).generic_string(), *std::move(text));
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
  std::lock_guard lock(folder->mutex);
  std::error_code ec;
  fs::remove_all(folder->path, ec);
  if (ec) return InternalError(fmt::format("{}: {}", folder->path.string(), ec.message()));
  return Status::Ok();
}

}  // namespace ero
