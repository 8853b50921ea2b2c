#include "server/rpc/worker_service.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "common/rpc/grpc_status.h"
#include "common/rpc/task_codec.h"
#include "common/web/replay_page.h"
#include "server/rpc/reply.h"

namespace ero {
namespace {

constexpr int kMaxResultsPerCall = 1024;
constexpr int kMaxHeartbeatTasks = 4096;

}  // namespace

namespace {

template <class Request, class Response>
class ArenaHolder final : public grpc::MessageHolder<Request, Response> {
 public:
  ArenaHolder() {
    this->set_request(google::protobuf::Arena::CreateMessage<Request>(&arena_));
    this->set_response(google::protobuf::Arena::CreateMessage<Response>(&arena_));
  }
  void Release() override { delete this; }

 private:
  google::protobuf::Arena arena_;  // owns the messages
};

// Written in place on the response's arena, each task pointing at its settings as the
// scheduler encoded them once per project and environment (EncodeTaskBorrowing): the arena
// keeps them alive until the call has ended and the response is freed.
void Encode(const std::vector<LeasedTask>& tasks, v1::LeaseResponse& response) {
  using KeptAlive = std::vector<std::shared_ptr<const v1::EvaluationSpec>>;
  KeptAlive* kept = response.GetArena() != nullptr
                        ? google::protobuf::Arena::Create<KeptAlive>(response.GetArena())
                        : nullptr;
  for (const LeasedTask& t : tasks) {
    EncodeTaskBorrowing(*response.add_tasks(), t.task_id, t.project_id, t.task.generation,
                        t.task.individual, t.task.environment, t.genome(), *t.evaluation,
                        t.task.seed, t.replay_steps_per_frame);
    if (kept && (kept->empty() || kept->back() != t.evaluation)) kept->push_back(t.evaluation);
  }
}

}  // namespace

template <class Request, class Response>
grpc::MessageHolder<Request, Response>*
WorkerServiceImpl::ArenaAllocator<Request, Response>::AllocateMessages() {
  return new ArenaHolder<Request, Response>();
}

WorkerServiceImpl::WorkerServiceImpl(Scheduler& scheduler, Scheduler::Options options,
                                     Tokens tokens)
    : scheduler_(scheduler), options_(std::move(options)), tokens_(std::move(tokens)) {
  SetMessageAllocatorFor_LeaseTasks(&lease_allocator_);
  SetMessageAllocatorFor_SubmitResults(&submit_allocator_);
}

Status WorkerServiceImpl::Allowed(grpc::CallbackServerContext* context) const {
  return Authorize(context, tokens_, Role::kWorker);
}

grpc::ServerUnaryReactor* WorkerServiceImpl::Register(grpc::CallbackServerContext* context,
                                                      const v1::RegisterRequest* request,
                                                      v1::RegisterResponse* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  if (request->protocol_version() != kProtocolVersion) {
    return Reply(context, FailedPreconditionError(fmt::format(
                              "protocol version {} is not this server's ({}): run an ero-worker "
                              "of the same release as ero-server",
                              request->protocol_version(), kProtocolVersion)));
  }
  if (request->threads() < 1 || request->threads() > 4096) {
    return Reply(context, InvalidArgumentError(fmt::format(
                              "threads: must be in [1, 4096], got {}", request->threads())));
  }
  if (request->name().size() > 256) {
    return Reply(context, InvalidArgumentError("name: at most 256 characters"));
  }
  const std::string name = request->name().empty() ? context->peer() : request->name();
  const std::uint64_t id = scheduler_.RegisterWorker(name, static_cast<int>(request->threads()));
  spdlog::info("worker {} '{}' registered from {} with {} threads", id, name, context->peer(),
               request->threads());
  response->set_worker_id(id);
  response->set_lease_seconds(options_.lease_seconds);
  response->set_heartbeat_seconds(options_.heartbeat_seconds);
  return Reply(context, Status::Ok());
}

grpc::ServerUnaryReactor* WorkerServiceImpl::LeaseTasks(grpc::CallbackServerContext* context,
                                                        const v1::LeaseRequest* request,
                                                        v1::LeaseResponse* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  if (request->max_tasks() < 1 ||
      request->max_tasks() > static_cast<std::uint32_t>(options_.max_tasks_per_lease)) {
    return Reply(context, InvalidArgumentError(fmt::format("max_tasks: must be in [1, {}], got {}",
                                                           options_.max_tasks_per_lease,
                                                           request->max_tasks())));
  }
  if (!(request->wait_seconds() >= 0.0 && request->wait_seconds() <= options_.max_wait_seconds)) {
    return Reply(context, InvalidArgumentError(fmt::format("wait_seconds: must be in [0, {:g}], got {:g}",
                                                           options_.max_wait_seconds,
                                                           request->wait_seconds())));
  }
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  // The call stays open until the scheduler answers (at once, or when tasks appear, or when
  // the wait runs out); gRPC keeps `response` alive until Finish.
  // A worker that dies with its long poll open cancels the call: the poll is then given no
  // tasks (they would be lost with it, and charged an attempt when their leases ran out).
  scheduler_.Lease(
      request->worker_id(), static_cast<int>(request->max_tasks()), request->wait_seconds(),
      [reactor, response](StatusOr<std::vector<LeasedTask>> tasks) {
        if (tasks.ok()) Encode(*tasks, *response);
        reactor->Finish(ToGrpc(tasks.status()));
      },
      [context] { return context->IsCancelled(); });
  return reactor;
}

grpc::ServerUnaryReactor* WorkerServiceImpl::Heartbeat(grpc::CallbackServerContext* context,
                                                       const v1::HeartbeatRequest* request,
                                                       v1::HeartbeatResponse* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  if (request->task_ids_size() > kMaxHeartbeatTasks) {
    return Reply(context, InvalidArgumentError(fmt::format("task_ids: at most {}, got {}",
                                                           kMaxHeartbeatTasks,
                                                           request->task_ids_size())));
  }
  StatusOr<std::vector<std::uint64_t>> cancelled = scheduler_.Heartbeat(
      request->worker_id(), {request->task_ids().begin(), request->task_ids().end()});
  if (cancelled.ok()) {
    for (std::uint64_t id : *cancelled) response->add_cancelled_task_ids(id);
  }
  return Reply(context, cancelled.status());
}

grpc::ServerUnaryReactor* WorkerServiceImpl::SubmitResults(grpc::CallbackServerContext* context,
                                                           const v1::SubmitResultsRequest* request,
                                                           v1::SubmitResultsResponse* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  if (request->results_size() > kMaxResultsPerCall) {
    return Reply(context, InvalidArgumentError(fmt::format("results: at most {}, got {}",
                                                           kMaxResultsPerCall,
                                                           request->results_size())));
  }
  std::vector<TaskOutcome> outcomes;
  for (const v1::TaskResult& r : request->results()) {
    if (r.result().learned_sizes_size() > 4096) {
      return Reply(context, InvalidArgumentError(fmt::format(
                                "results: task {}: learned_sizes: at most 4096", r.task_id())));
    }
    TaskOutcome outcome{r.task_id(), FromProto(r.result()), r.wall_seconds(), nullptr};
    if (r.has_replay()) {
      // A recording that does not hold together is no recording: the task is tried again.
      const std::string problem = web::ReplayProblem(r.replay());
      if (problem.empty()) {
        outcome.replay = std::make_shared<const v1::Replay>(r.replay());
      } else {
        spdlog::warn("worker {}: task {}: replay dropped: {}", request->worker_id(), r.task_id(),
                     problem);
      }
    }
    outcomes.push_back(std::move(outcome));
  }
  const SubmitSummary summary = scheduler_.Submit(request->worker_id(), std::move(outcomes));
  response->set_accepted(static_cast<std::uint32_t>(summary.accepted));
  response->set_ignored(static_cast<std::uint32_t>(summary.ignored));
  response->set_refused(static_cast<std::uint32_t>(summary.refused));
  for (const std::uint64_t id : summary.handed_over) response->add_handed_over_task_ids(id);
  // Refusals are logged (a faulty or hostile worker shows here), a few per call.
  for (std::size_t i = 0; i < summary.refusals.size() && i < 3; ++i) {
    spdlog::warn("worker {} ({}): result refused: {}", request->worker_id(), context->peer(),
                 summary.refusals[i]);
  }
  for (const std::string& d : summary.disagreements) {
    spdlog::error("{} (reported by worker {}, {})", d, request->worker_id(), context->peer());
  }
  if (summary.refusals.size() > 3) {
    spdlog::warn("worker {}: {} more results refused in the same call", request->worker_id(),
                 summary.refusals.size() - 3);
  }
  return Reply(context, Status::Ok());
}

grpc::ServerUnaryReactor* WorkerServiceImpl::ReleaseTasks(grpc::CallbackServerContext* context,
                                                          const v1::ReleaseTasksRequest* request,
                                                          v1::ReleaseTasksResponse* response) {
  if (Status denied = Allowed(context); !denied.ok()) return Reply(context, denied);
  if (request->task_ids_size() > kMaxHeartbeatTasks) {
    return Reply(context, InvalidArgumentError(fmt::format("task_ids: at most {}, got {}",
                                                           kMaxHeartbeatTasks,
                                                           request->task_ids_size())));
  }
  const int released = scheduler_.Release(
      request->worker_id(), {request->task_ids().begin(), request->task_ids().end()});
  response->set_released(static_cast<std::uint32_t>(released));
  if (released > 0) spdlog::info("worker {} gave back {} tasks", request->worker_id(), released);
  return Reply(context, Status::Ok());
}

}  // namespace ero
