#include "worker/remote/remote_worker.h"

#include <fmt/format.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include "common/cli/exit_codes.h"
#include "common/evaluation/evaluation_result.h"
#include "common/rpc/auth.h"
#include "common/rpc/grpc_status.h"
#include "common/rpc/task_codec.h"
#include "ero/v1/service.grpc.pb.h"
#include "worker/sim/evaluation.h"
#include "worker/sim/replay_recorder.h"

namespace ero {
namespace {

using Clock = std::chrono::steady_clock;

std::chrono::system_clock::time_point In(double seconds) {
  return std::chrono::system_clock::now() +
         std::chrono::milliseconds(static_cast<long>(seconds * 1000.0));
}

// Fault injection for the reliability tests (docs/reliability.md): with
// ERO_FAULT_CRASH_TASK=GENERATION:INDIVIDUAL set, the worker process aborts when it is given that
// task, as a worker would that a poison genome crashes.
void CrashIfPoison(const v1::Task& task) {
  static const char* poison = std::getenv("ERO_FAULT_CRASH_TASK");
  if (!poison) return;
  unsigned generation = 0, individual = 0;
  if (std::sscanf(poison, "%u:%u", &generation, &individual) == 2 &&
      task.generation() == generation && task.individual() == individual) {
    spdlog::critical("ERO_FAULT_CRASH_TASK: crashing on task {} (generation {}, individual {})",
                     task.task_id(), generation, individual);
    spdlog::default_logger()->flush();
    std::abort();
  }
}

class RemoteWorker {
 public:
  RemoteWorker(const RemoteWorkerOptions& options, const std::atomic<bool>& stop)
      : options_(options), stop_(stop) {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(kMaxMessageBytes);
    args.SetMaxSendMessageSize(kMaxMessageBytes);
    args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 20000);
    args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 10000);
    args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
    args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 500);
    args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, static_cast<int>(options.max_backoff * 1000));
    channel_ = grpc::CreateCustomChannel(
        options.server,
        options.credentials ? options.credentials : grpc::InsecureChannelCredentials(), args);
    stub_ = v1::WorkerService::NewStub(channel_);
    name_ = options.name;
    if (name_.empty()) {
      char host[256] = {};
      gethostname(host, sizeof host - 1);
      name_ = fmt::format("{}-{}", host, getpid());
    }
  }

  int Run() {
    std::thread heartbeat([this] { HeartbeatLoop(); });
    std::vector<std::thread> threads;
    for (int i = 0; i < options_.threads; ++i) threads.emplace_back([this] { WorkLoop(); });
    for (std::thread& t : threads) t.join();
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    wake_.notify_all();
    heartbeat.join();
    return refused_ ? exit_code::kUnreachable : exit_code::kOk;
  }

 private:
  bool Stopping() const { return stop_.load() || refused_.load(); }

  // Sleeps, unless told to stop.
  void Sleep(double seconds) {
    std::unique_lock lock(mutex_);
    wake_.wait_for(lock, std::chrono::duration<double>(seconds),
                   [this] { return done_ || Stopping(); });
  }

  // The next back-off delay of a thread (`attempt` counts failures in a row).
  double Backoff(int attempt) const {
    return std::min(options_.max_backoff, 0.5 * std::pow(2.0, std::min(attempt, 16)));
  }

  void Lost(const grpc::Status& status) {
    std::lock_guard lock(mutex_);
    if (!lost_) {
      spdlog::warn("cannot reach server at {}: {}; retrying", options_.server,
                   status.error_message());
      lost_ = true;
    }
  }
  void Reached() {
    std::lock_guard lock(mutex_);
    if (lost_) spdlog::info("server at {} reached again", options_.server);
    lost_ = false;
  }

  // The worker id, registering first when there is none. 0 when the server cannot be reached.
  std::uint64_t EnsureRegistered() {
    std::lock_guard lock(register_mutex_);
    {
      std::lock_guard state(mutex_);
      if (worker_id_) return worker_id_;
    }
    v1::RegisterRequest request;
    request.set_protocol_version(kProtocolVersion);
    request.set_name(name_);
    request.set_threads(static_cast<std::uint32_t>(options_.threads));
    v1::RegisterResponse response;
    grpc::ClientContext context;
    Prepare(context, 10.0);
    const grpc::Status status = stub_->Register(&context, request, &response);
    if (status.error_code() == grpc::StatusCode::FAILED_PRECONDITION ||
        status.error_code() == grpc::StatusCode::INVALID_ARGUMENT ||
        status.error_code() == grpc::StatusCode::UNAUTHENTICATED ||
        status.error_code() == grpc::StatusCode::PERMISSION_DENIED) {
      spdlog::error("server at {} refused this worker: {}", options_.server,
                    status.error_message());
      refused_ = true;
      wake_.notify_all();
      return 0;
    }
    if (!status.ok()) {
      Lost(status);
      return 0;
    }
    Reached();
    std::lock_guard state(mutex_);
    worker_id_ = response.worker_id();
    heartbeat_seconds_ = std::max(0.1, response.heartbeat_seconds());
    spdlog::info("registered with {} as worker {} ('{}', {} threads)", options_.server, worker_id_,
                 name_, options_.threads);
    return worker_id_;
  }

  // A call's token and its deadline, `seconds` from now.
  void Prepare(grpc::ClientContext& context, double seconds) const {
    AddToken(context, options_.token);
    context.set_deadline(In(seconds));
  }

  void Forget(std::uint64_t id) {
    std::lock_guard lock(mutex_);
    if (worker_id_ == id) worker_id_ = 0;
  }

  void WorkLoop() {
    int failures = 0;
    while (!Stopping()) {
      const std::uint64_t id = EnsureRegistered();
      if (!id) {
        Sleep(Backoff(failures++));
        continue;
      }
      v1::LeaseRequest request;
      request.set_worker_id(id);
      request.set_max_tasks(1);
      request.set_wait_seconds(options_.wait_seconds);
      v1::LeaseResponse response;
      grpc::ClientContext context;
      Prepare(context, options_.wait_seconds + 10.0);
      const grpc::Status status = stub_->LeaseTasks(&context, request, &response);
      if (status.error_code() == grpc::StatusCode::NOT_FOUND) {
        spdlog::info("server at {} no longer knows worker {}: registering again", options_.server, id);
        Forget(id);
        continue;
      }
      if (!status.ok()) {
        Lost(status);
        Sleep(Backoff(failures++));
        continue;
      }
      failures = 0;
      Reached();
      if (Stopping() && response.tasks_size() > 0) {
        // Leased while the stop came: given back untouched.
        std::vector<std::uint64_t> ids;
        for (const v1::Task& task : response.tasks()) ids.push_back(task.task_id());
        Release(id, ids);
        continue;
      }
      for (const v1::Task& task : response.tasks()) Evaluate(id, task);
    }
  }

  void Evaluate(std::uint64_t id, const v1::Task& task) {
    {
      std::lock_guard lock(mutex_);
      in_flight_.insert(task.task_id());
    }
    CrashIfPoison(task);
    const auto start = Clock::now();
    EvaluationResult result;
    std::optional<v1::Replay> replay;
    StatusOr<DecodedTask> decoded = DecodeTask(task);
    if (decoded.ok() && decoded->replay_steps_per_frame > 0) {
      replay = RecordTest(decoded->genome, decoded->options, decoded->seed,
                          decoded->replay_steps_per_frame, "", &result);
    } else if (decoded.ok()) {
      result = ero::Evaluate(decoded->genome, decoded->options, decoded->seed);
    } else {
      // A task this worker cannot read scores as invalid, with the reason.
      spdlog::error("{}", decoded.status().message());
      result.stop_reason = StopReason::kInvalid;
      result.stop_detail = std::string(decoded.status().message());
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    bool cancelled = false;
    {
      std::lock_guard lock(mutex_);
      in_flight_.erase(task.task_id());
      cancelled = cancelled_.erase(task.task_id()) > 0;
    }
    if (cancelled) {
      spdlog::info("task {} was taken back by the server; its result is dropped", task.task_id());
      return;
    }
    v1::SubmitResultsRequest request;
    request.set_worker_id(id);
    v1::TaskResult* r = request.add_results();
    r->set_task_id(task.task_id());
    *r->mutable_result() = ToProto(result);
    r->set_wall_seconds(seconds);
    if (replay) *r->mutable_replay() = *std::move(replay);
    // A few tries; after that the lease runs out and another worker evaluates the task again.
    for (int attempt = 0; attempt < 4; ++attempt) {
      v1::SubmitResultsResponse response;
      grpc::ClientContext context;
      Prepare(context, 30.0);
      const grpc::Status status = stub_->SubmitResults(&context, request, &response);
      if (status.ok()) {
        if (response.refused() > 0) {
          spdlog::error("result of task {} refused by the server (see its log for why)",
                        task.task_id());
        } else if (response.ignored() > 0) {
          spdlog::info("result of task {} ignored by the server (late, duplicated or cancelled)",
                       task.task_id());
        }
        return;
      }
      if (status.error_code() != grpc::StatusCode::UNAVAILABLE &&
          status.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED) {
        spdlog::error("result of task {} refused: {}", task.task_id(), status.error_message());
        return;
      }
      Lost(status);
      if (stop_.load() && attempt >= 1) return;
      Sleep(Backoff(attempt));
    }
  }

  // Gives tasks back to the server without evaluating them (it queues them again at once).
  void Release(std::uint64_t id, const std::vector<std::uint64_t>& tasks) {
    if (!id || tasks.empty()) return;
    v1::ReleaseTasksRequest request;
    request.set_worker_id(id);
    for (std::uint64_t t : tasks) request.add_task_ids(t);
    v1::ReleaseTasksResponse response;
    grpc::ClientContext context;
    Prepare(context, 5.0);
    const grpc::Status status = stub_->ReleaseTasks(&context, request, &response);
    if (status.ok()) {
      spdlog::info("gave {} tasks back to the server", response.released());
    } else {
      spdlog::warn("could not give tasks back ({}); their leases will run out",
                   status.error_message());
    }
  }

  void HeartbeatLoop() {
    std::optional<Clock::time_point> stopped;
    Clock::time_point last_beat = Clock::now();
    for (;;) {
      double period = 0.0;
      {
        std::unique_lock lock(mutex_);
        period = heartbeat_seconds_;
        // Often enough to see a stop and keep its grace period; beats keep their own pace.
        const double wait = std::min(period, 0.25);
        wake_.wait_for(lock, std::chrono::duration<double>(wait), [this] { return done_; });
        if (done_) return;
      }
      if (Stopping() && !stopped) stopped = Clock::now();
      if (stopped && std::chrono::duration<double>(Clock::now() - *stopped).count() >
                         options_.stop_grace_seconds) {
        std::vector<std::uint64_t> running;
        std::uint64_t id = 0;
        {
          std::lock_guard lock(mutex_);
          running.assign(in_flight_.begin(), in_flight_.end());
          id = worker_id_;
        }
        spdlog::warn("{} tasks still running {:g} s after the stop: giving them back", running.size(),
                     options_.stop_grace_seconds);
        Release(id, running);
        spdlog::default_logger()->flush();
        std::_Exit(0);
      }
      // Heartbeats keep their own pace while the loop wakes more often.
      if (std::chrono::duration<double>(Clock::now() - last_beat).count() < period * 0.99) continue;
      last_beat = Clock::now();
      std::uint64_t id = 0;
      v1::HeartbeatRequest request;
      {
        std::lock_guard lock(mutex_);
        id = worker_id_;
        for (std::uint64_t t : in_flight_) request.add_task_ids(t);
      }
      if (!id) continue;
      request.set_worker_id(id);
      v1::HeartbeatResponse response;
      grpc::ClientContext context;
      Prepare(context, std::max(1.0, period));
      const grpc::Status status = stub_->Heartbeat(&context, request, &response);
      if (status.error_code() == grpc::StatusCode::NOT_FOUND) {
        Forget(id);
      } else if (status.ok()) {
        std::lock_guard lock(mutex_);
        for (std::uint64_t t : response.cancelled_task_ids()) {
          if (in_flight_.count(t)) cancelled_.insert(t);
        }
      }
    }
  }

  RemoteWorkerOptions options_;
  const std::atomic<bool>& stop_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::WorkerService::Stub> stub_;
  std::string name_;
  std::mutex register_mutex_;  // one registration at a time
  std::mutex mutex_;
  std::condition_variable wake_;
  std::uint64_t worker_id_ = 0;
  double heartbeat_seconds_ = 10.0;
  std::set<std::uint64_t> in_flight_;
  std::set<std::uint64_t> cancelled_;
  bool lost_ = false;
  bool done_ = false;
  std::atomic<bool> refused_{false};
};

}  // namespace

int RunRemoteWorker(const RemoteWorkerOptions& options, const std::atomic<bool>& stop) {
  RemoteWorker worker(options, stop);
  return worker.Run();
}

}  // namespace ero
