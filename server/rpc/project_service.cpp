#include "server/rpc/project_service.h"

#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "common/rpc/auth.h"
#include "common/rpc/grpc_status.h"
#include "common/rpc/task_codec.h"
#include "server/project/project_spec.h"
#include "server/rpc/reply.h"

namespace ero {
namespace {

constexpr std::size_t kChunkBytes = 1 << 20;

template <typename T>
grpc::ServerUnaryReactor* ReplyWith(grpc::CallbackServerContext* context, StatusOr<T> result,
                                    T* response) {
  if (result.ok()) *response = *std::move(result);
  return Reply(context, result.status());
}

// A stream refused before it starts.
template <typename T>
class Refused final : public grpc::ServerWriteReactor<T> {
 public:
  explicit Refused(const Status& status) { this->Finish(ToGrpc(status)); }
  void OnDone() override { delete this; }
};

// Streams prepared chunks, one write at a time.
class ChunkWriter final : public grpc::ServerWriteReactor<v1::FileChunk> {
 public:
  explicit ChunkWriter(StatusOr<std::vector<v1::FileChunk>> chunks) {
    if (!chunks.ok()) {
      Finish(ToGrpc(chunks.status()));
      return;
    }
    chunks_ = *std::move(chunks);
    Next();
  }
  void OnWriteDone(bool ok) override {
    if (!ok) {
      Finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "the client went away"));
      return;
    }
    Next();
  }
  void OnDone() override { delete this; }

 private:
  void Next() {
    if (next_ == chunks_.size()) {
      Finish(grpc::Status::OK);
      return;
    }
    StartWrite(&chunks_[next_++]);
  }
  std::vector<v1::FileChunk> chunks_;
  std::size_t next_ = 0;
};

// Events from the scheduler, written as the stream allows; ends after the project's last.
// One thread at a time issues the stream's operations (`busy`), never under the lock (gRPC may
// run a reaction inline), and Finish comes only when no write is in flight.
class WatchWriter final : public grpc::ServerWriteReactor<v1::WatchEvent> {
 public:
  explicit WatchWriter(Scheduler& scheduler)
      : scheduler_(scheduler), shared_(std::make_shared<Shared>()) {
    shared_->writer = this;
  }

  // Starts watching; the first event comes at once.
  void Start(std::uint64_t project) {
    std::weak_ptr<Shared> weak = shared_;
    StatusOr<std::uint64_t> id = scheduler_.Watch(project, [weak](const v1::WatchEvent& event) {
      std::shared_ptr<Shared> shared = weak.lock();
      if (!shared) return;
      {
        std::lock_guard lock(shared->mutex);
        if (shared->finish || shared->finish_called) return;
        shared->queue.push_back(event);
      }
      Drive(shared);
    });
    {
      std::lock_guard lock(shared_->mutex);
      if (id.ok()) {
        shared_->watch = *id;
      } else {
        shared_->finish = ToGrpc(id.status());
      }
    }
    Drive(shared_);
  }

  void OnWriteDone(bool ok) override {
    {
      std::lock_guard lock(shared_->mutex);
      shared_->writing = false;
      const bool last = Final(shared_->queue.front());
      shared_->queue.pop_front();
      if (!shared_->finish) {
        if (!ok) shared_->finish = grpc::Status(grpc::StatusCode::UNAVAILABLE, "client gone");
        else if (last) shared_->finish = grpc::Status::OK;
      }
    }
    Drive(shared_);
  }
  void OnCancel() override {
    {
      std::lock_guard lock(shared_->mutex);
      if (!shared_->finish) shared_->finish = grpc::Status::CANCELLED;
    }
    Drive(shared_);
  }
  void OnDone() override {
    std::uint64_t watch = 0;
    {
      std::lock_guard lock(shared_->mutex);
      shared_->writer = nullptr;
      watch = shared_->watch;
    }
    if (watch) scheduler_.Unwatch(watch);
    delete this;
  }

 private:
  struct Shared {
    std::mutex mutex;
    std::deque<v1::WatchEvent> queue;  // the front is being written while `writing`
    bool writing = false;
    std::optional<grpc::Status> finish;  // to finish with, once no write is in flight
    bool finish_called = false;
    bool busy = false;   // a thread is issuing an operation
    bool again = false;  // more work arrived while busy
    std::uint64_t watch = 0;
    WatchWriter* writer = nullptr;
  };

  static bool Final(const v1::WatchEvent& event) {
    const v1::ProjectState s = event.status().state();
    return s == v1::PROJECT_FINISHED || s == v1::PROJECT_FAILED || s == v1::PROJECT_REMOVED;
  }

  // Issues whatever the state calls for — the next write or the finish — until nothing is due.
  static void Drive(std::shared_ptr<Shared> shared) {  // by value: the reactor may go
    std::unique_lock lock(shared->mutex);
    if (shared->busy) {
      shared->again = true;
      return;
    }
    shared->busy = true;
    for (;;) {
      shared->again = false;
      WatchWriter* writer = shared->writer;
      if (!writer || shared->finish_called || shared->writing) break;
      if (shared->finish) {
        shared->finish_called = true;
        const grpc::Status status = *shared->finish;
        lock.unlock();
        writer->Finish(status);
        lock.lock();
        break;
      }
      if (shared->queue.empty()) break;
      shared->writing = true;
      const v1::WatchEvent* next = &shared->queue.front();
      lock.unlock();
      writer->StartWrite(next);
      lock.lock();
      if (!shared->again) break;
    }
    shared->busy = false;
    const bool again = shared->again;
    lock.unlock();
    if (again) Drive(shared);
  }

  Scheduler& scheduler_;
  std::shared_ptr<Shared> shared_;
};

}  // namespace

ProjectServiceImpl::ProjectServiceImpl(ServerCore& core, std::function<double()> unix_clock,
                                       Tokens tokens)
    : core_(core),
      scheduler_(core.scheduler()),
      unix_clock_(std::move(unix_clock)),
      tokens_(std::move(tokens)) {}

Status ProjectServiceImpl::Allowed(grpc::CallbackServerContext* context) const {
  return Authorize(context, tokens_, Role::kClient);
}

grpc::ServerUnaryReactor* ProjectServiceImpl::SubmitProject(
    grpc::CallbackServerContext* context, const v1::SubmitProjectRequest* request,
    v1::SubmitProjectResponse* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  const StatusOr<std::uint64_t> id = core_.Submit(request->spec(), unix_clock_(), context->peer());
  if (id.ok()) response->set_project_id(*id);
  return Reply(context, id.status());
}

grpc::ServerUnaryReactor* ProjectServiceImpl::ListProjects(grpc::CallbackServerContext* context,
                                                           const v1::ListProjectsRequest*,
                                                           v1::ListProjectsResponse* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  for (v1::ProjectStatus& s : scheduler_.List()) *response->add_projects() = std::move(s);
  return Reply(context, Status::Ok());
}

grpc::ServerUnaryReactor* ProjectServiceImpl::GetProject(grpc::CallbackServerContext* context,
                                                         const v1::ProjectRequest* request,
                                                         v1::ProjectStatus* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  return ReplyWith(context, scheduler_.Get(request->project_id()), response);
}

grpc::ServerUnaryReactor* ProjectServiceImpl::PauseProject(grpc::CallbackServerContext* context,
                                                           const v1::ProjectRequest* request,
                                                           v1::ProjectStatus* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  return ReplyWith(context, core_.Pause(request->project_id()), response);
}

grpc::ServerUnaryReactor* ProjectServiceImpl::ResumeProject(grpc::CallbackServerContext* context,
                                                            const v1::ProjectRequest* request,
                                                            v1::ProjectStatus* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  return ReplyWith(context, core_.Resume(request->project_id()), response);
}

grpc::ServerUnaryReactor* ProjectServiceImpl::RemoveProject(grpc::CallbackServerContext* context,
                                                            const v1::ProjectRequest* request,
                                                            v1::ProjectStatus* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  return ReplyWith(context, core_.Remove(request->project_id()), response);
}

grpc::ServerWriteReactor<v1::FileChunk>* ProjectServiceImpl::DownloadResults(
    grpc::CallbackServerContext* context, const v1::ProjectRequest* request) {
  if (Status denied = Allowed(context); !denied.ok()) return new ChunkWriter(denied);
  const std::uint64_t id = request->project_id();
  StatusOr<std::vector<v1::FileChunk>> chunks = [&]() -> StatusOr<std::vector<v1::FileChunk>> {
    if (StatusOr<v1::ProjectStatus> s = scheduler_.Get(id); !s.ok()) return s.status();
    ERO_ASSIGN_OR_RETURN(auto files, core_.Snapshot(id));  // path, contents
    std::vector<v1::FileChunk> out;
    for (const auto& [path, data] : files) {
      std::size_t at = 0;
      do {
        v1::FileChunk chunk;
        chunk.set_path(path);
        const std::size_t n = std::min(kChunkBytes, data.size() - at);
        chunk.set_data(data.substr(at, n));
        at += n;
        chunk.set_end_of_file(at == data.size());
        out.push_back(std::move(chunk));
      } while (at < data.size());
    }
    return out;
  }();
  return new ChunkWriter(std::move(chunks));
}

grpc::ServerWriteReactor<v1::WatchEvent>* ProjectServiceImpl::WatchProject(
    grpc::CallbackServerContext* context, const v1::ProjectRequest* request) {
  if (Status denied = Allowed(context); !denied.ok()) return new Refused<v1::WatchEvent>(denied);
  auto* writer = new WatchWriter(scheduler_);
  writer->Start(request->project_id());
  return writer;
}

grpc::ServerUnaryReactor* ProjectServiceImpl::GetStatistics(grpc::CallbackServerContext* context,
                                                            const v1::ProjectRequest* request,
                                                            v1::ProjectStatistics* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  return ReplyWith(context, scheduler_.Statistics(request->project_id()), response);
}

grpc::ServerUnaryReactor* ProjectServiceImpl::ListWorkers(grpc::CallbackServerContext* context,
                                                          const v1::ListWorkersRequest*,
                                                          v1::ListWorkersResponse* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  for (v1::WorkerInfo& w : scheduler_.Workers()) *response->add_workers() = std::move(w);
  return Reply(context, Status::Ok());
}

}  // namespace ero
