#include "worker/remote/remote_worker.h"

#include <fmt/format.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include "common/cli/exit_codes.h"
#include "common/rpc/auth.h"
#include "common/rpc/grpc_status.h"
#include "common/rpc/task_codec.h"
#include "ero/v1/service.grpc.pb.h"
#include "worker/remote/task_run.h"

namespace ero {
namespace {

using Clock = std::chrono::steady_clock;

std::chrono::system_clock::time_point In(double seconds) {
  return std::chrono::system_clock::now() +
         std::chrono::milliseconds(static_cast<long>(seconds * 1000.0));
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
    std::thread sender([this] { SendLoop(); });
    std::vector<std::thread> threads;
    for (int i = 0; i < options_.threads; ++i) threads.emplace_back([this] { EvaluateLoop(); });
    FetchLoop();  // until the stop
    for (std::thread& t : threads) t.join();
    {
      std::lock_guard lock(mutex_);
      evaluating_done_ = true;
    }
    wake_.notify_all();
    sender.join();  // every result sent (or given up on)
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

  // The tasks this worker holds at most: one per thread and `prefetch` more ready, so that a
  // thread that finishes finds its next task here instead of waiting on the network (the
  // server allows its threads plus 2).
  int Target() const { return options_.threads + options_.prefetch; }

  // One thread leases for all: as many tasks as there is room for, in one call.
  void FetchLoop() {
    int failures = 0;
    while (!Stopping()) {
      const std::uint64_t id = EnsureRegistered();
      if (!id) {
        Sleep(Backoff(failures++));
        continue;
      }
      int want = 0;
      {
        std::unique_lock lock(mutex_);
        // (A stop is a flag set elsewhere: looked at again every 250 ms.)
        while (!Stopping() && static_cast<int>(in_flight_.size()) >= Target()) {
          wake_.wait_for(lock, std::chrono::milliseconds(250));
        }
        if (Stopping()) break;
        want = std::min(kMaxTasksPerLease, Target() - static_cast<int>(in_flight_.size()));
      }
      v1::LeaseRequest request;
      request.set_worker_id(id);
      request.set_max_tasks(static_cast<std::uint32_t>(want));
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
        break;
      }
      {
        std::lock_guard lock(mutex_);
        for (v1::Task& task : *response.mutable_tasks()) {
          in_flight_.insert(task.task_id());
          ready_.push_back(Held{id, std::move(task)});
        }
      }
      wake_.notify_all();
    }
    GiveBackReady(/*end_wait=*/false);
  }

  // Stopping: the tasks not started go back at once. With `end_wait` the call is made even when
  // there are none: it also ends the long poll of FetchLoop on the server's side, which answers it
  // with no tasks (a lease that came meanwhile is given back by FetchLoop).
  void GiveBackReady(bool end_wait) {
    std::vector<std::uint64_t> unstarted;
    std::uint64_t id = 0;
    {
      std::lock_guard lock(mutex_);
      for (const Held& held : ready_) {
        unstarted.push_back(held.task.task_id());
        in_flight_.erase(held.task.task_id());
      }
      ready_.clear();
      id = worker_id_;
    }
    wake_.notify_all();
    if (end_wait || !unstarted.empty()) Release(id, unstarted);
  }

  // A simulation thread: the next ready task, evaluated; its result queued for the sender.
  void EvaluateLoop() {
    for (;;) {
      Held held;
      std::uint64_t id = 0;
      // Taken over or back once started, it is stopped midway (StopLocked) and not sent.
      std::atomic<bool> stop{false};
      {
        std::unique_lock lock(mutex_);
        while (!Stopping() && ready_.empty()) wake_.wait_for(lock, std::chrono::milliseconds(250));
        if (Stopping()) return;  // the fetcher gives the ready tasks back
        held = std::move(ready_.front());
        ready_.pop_front();
        id = held.task.task_id();
        const bool taken_over = handed_over_.erase(id) > 0;
        if (taken_over) spdlog::info("task {} was taken over by another worker", id);
        if (cancelled_.erase(id) > 0 || taken_over) {
          in_flight_.erase(id);  // taken back by the server, or over by another: not evaluated
          continue;
        }
        running_[id] = &stop;
      }
      v1::TaskResult result = RunTask(held.task, &stop);
      {
        std::lock_guard lock(mutex_);
        running_.erase(id);
        in_flight_.erase(id);
        const bool taken_over = handed_over_.erase(id) > 0;
        const bool taken_back = cancelled_.erase(id) > 0;
        if (stop.load() && held.task.replay_steps_per_frame() == 0) {  // (a replay runs on)
          spdlog::info("task {} stopped midway: {}", id,
                       taken_over ? "taken over by another worker" : "taken back by the server");
        } else if (taken_back) {
          spdlog::info("task {} was taken back by the server; its result is dropped", id);
        } else {  // (taken over as it ended: sent all the same, the first result counts)
          results_.push_back(Finished{held.worker, std::move(result)});
        }
      }
      wake_.notify_all();
    }
  }

  // A task this worker runs now stops at its next step.
  void StopLocked(std::uint64_t id) {
    if (const auto it = running_.find(id); it != running_.end()) it->second->store(true);
  }

  // One thread sends results: all those finished since its last call, in one call per
  // registration they were leased under; the threads go on evaluating meanwhile.
  void SendLoop() {
    for (;;) {
      std::vector<Finished> batch;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [this] { return !results_.empty() || evaluating_done_; });
        if (results_.empty()) return;
        batch.swap(results_);
      }
      std::map<std::uint64_t, v1::SubmitResultsRequest> requests;
      for (Finished& f : batch) {
        v1::SubmitResultsRequest& request = requests[f.worker];
        request.set_worker_id(f.worker);
        *request.add_results() = std::move(f.result);
      }
      for (const auto& [worker, request] : requests) Send(request);
    }
  }

  void Send(const v1::SubmitResultsRequest& request) {
    // A few tries; after that the leases run out and other workers evaluate the tasks again.
    for (int attempt = 0; attempt < 4; ++attempt) {
      v1::SubmitResultsResponse response;
      grpc::ClientContext context;
      Prepare(context, 30.0);
      const grpc::Status status = stub_->SubmitResults(&context, request, &response);
      if (status.ok()) {
        {
          std::lock_guard lock(mutex_);  // taken over by an idle worker: not to be started here
          for (const std::uint64_t t : response.handed_over_task_ids()) {
            if (in_flight_.count(t)) handed_over_.insert(t);
            StopLocked(t);
          }
        }
        if (response.refused() > 0) {
          spdlog::error("{} of {} results refused by the server (see its log for why)",
                        response.refused(), request.results_size());
        } else if (response.ignored() > 0) {
          spdlog::info("{} of {} results ignored by the server (late, duplicated or cancelled)",
                       response.ignored(), request.results_size());
        }
        return;
      }
      if (status.error_code() != grpc::StatusCode::UNAVAILABLE &&
          status.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED) {
        spdlog::error("{} results refused: {}", request.results_size(), status.error_message());
        return;
      }
      Lost(status);
      if (stop_.load() && attempt >= 1) return;
      Sleep(Backoff(attempt));
    }
  }

  // Gives tasks back to the server without evaluating them (it queues them again at once).
  void Release(std::uint64_t id, const std::vector<std::uint64_t>& tasks) {
    if (!id) return;
    v1::ReleaseTasksRequest request;
    request.set_worker_id(id);
    for (std::uint64_t t : tasks) request.add_task_ids(t);
    v1::ReleaseTasksResponse response;
    grpc::ClientContext context;
    Prepare(context, 5.0);
    const grpc::Status status = stub_->ReleaseTasks(&context, request, &response);
    if (status.ok()) {
      if (!tasks.empty()) spdlog::info("gave {} tasks back to the server", response.released());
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
      if (Stopping() && !stopped) {
        stopped = Clock::now();
        GiveBackReady(/*end_wait=*/true);
      }
      if (stopped && std::chrono::duration<double>(Clock::now() - *stopped).count() >
                         options_.stop_grace_seconds) {
        std::vector<std::uint64_t> running;
        std::uint64_t id = 0;
        std::size_t still_running = 0;
        {
          std::lock_guard lock(mutex_);
          running.assign(in_flight_.begin(), in_flight_.end());
          still_running = running.size();
          // Finished but not sent yet: given back too (evaluated again elsewhere) rather than
          // lost with the process, where their leases would run out.
          for (const Finished& f : results_) running.push_back(f.result.task_id());
          results_.clear();
          id = worker_id_;
        }
        spdlog::warn("{} tasks still running {:g} s after the stop: giving them back",
                     still_running, options_.stop_grace_seconds);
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
          StopLocked(t);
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
  // A task leased under a registration (its worker id), and a result to send under it.
  struct Held {
    std::uint64_t worker = 0;
    v1::Task task;
  };
  struct Finished {
    std::uint64_t worker = 0;
    v1::TaskResult result;
  };
  std::deque<Held> ready_;                        // leased, not started
  std::vector<Finished> results_;                 // evaluated, not sent
  bool evaluating_done_ = false;                  // every simulation thread has ended
  std::set<std::uint64_t> in_flight_;             // leased and not finished: ready or running
  std::set<std::uint64_t> cancelled_;
  std::set<std::uint64_t> handed_over_;           // taken over by another worker
  std::map<std::uint64_t, std::atomic<bool>*> running_;  // started: each one's stop (EvaluateLoop)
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
