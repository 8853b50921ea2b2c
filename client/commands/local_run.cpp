#include "client/commands/local_run.h"

#include <atomic>
#include <chrono>
#include <thread>

#include "server/http/dashboard.h"

#include <future>
#include <utility>

#include "server/project/results_writer.h"
#include "server/scheduler/scheduler.h"
#include "worker/sim/evaluation.h"
#include "worker/sim/replay_recorder.h"

namespace ero {
namespace {

// The results folder, the summary and the progress lines; stops the workers at the end.
class LocalSink : public ProjectSink {
 public:
  LocalSink(std::unique_ptr<ResultsWriter> writer, RunSummary& summary, const Progress& progress,
            Scheduler& scheduler)
      : writer_(std::move(writer)), summary_(summary), progress_(progress),
        scheduler_(scheduler) {}

  Status OnGeneration(const GenerationRecord& record, bool last, double seconds) override {
    const Status written = writer_->Write(record, last);
    summary_.best_fitness.push_back(record.best_fitness);
    summary_.best_so_far.push_back(record.best_so_far);
    summary_.mean_fitness.push_back(record.mean_fitness);
    summary_.coverage.push_back(record.coverage);
    summary_.best_genomes.push_back(record.population[static_cast<std::size_t>(record.best)].genome);
    summary_.best_seeds.push_back(record.results[static_cast<std::size_t>(record.best)].seed);
    summary_.evaluations += record.evaluations;
    if (progress_) progress_(record, seconds);
    if (last || !written.ok()) scheduler_.Shutdown();
    return written;
  }

 private:
  std::unique_ptr<ResultsWriter> writer_;
  RunSummary& summary_;
  const Progress& progress_;
  Scheduler& scheduler_;
};

// Lease() made synchronous.
StatusOr<std::vector<LeasedTask>> LeaseAndWait(Scheduler& scheduler, std::uint64_t worker) {
  std::promise<StatusOr<std::vector<LeasedTask>>> promise;
  std::future<StatusOr<std::vector<LeasedTask>>> future = promise.get_future();
  // No Tick() runs here, so the wait lasts until tasks are queued or the run ends.
  scheduler.Lease(worker, 1, 1.0, [&promise](StatusOr<std::vector<LeasedTask>> tasks) {
    promise.set_value(std::move(tasks));
  });
  return future.get();
}

}  // namespace

StatusOr<RunSummary> RunLocally(ProjectOptions options, const std::filesystem::path& folder,
                                bool overwrite, ThreadPool& pool, const Progress& progress,
                                const LocalRunExtras* extras) {
  StatusOr<std::unique_ptr<ResultsWriter>> writer =
      ResultsWriter::Create(folder, SpecFromProject(options), overwrite);
  if (!writer.ok()) return writer.status();
  RunSummary summary;
  // The server's scheduler with this process's threads as its one worker.
  Scheduler scheduler(Scheduler::Options{});
  const std::uint64_t worker = scheduler.RegisterWorker("local", pool.size());
  const std::uint64_t project = scheduler.AddProject(
      std::move(options),
      std::make_unique<LocalSink>(*std::move(writer), summary, progress, scheduler));
  // The dashboard reads the scheduler, whose activity samples (the efficiency graph) need
  // time to pass: a ticker, as the server has, while it serves; the same thread reports the
  // status.
  std::unique_ptr<Dashboard> served;
  std::thread ticker;
  std::atomic<bool> done{false};
  if (extras && !extras->http.empty()) {
    DashboardOptions http;
    http.listen = extras->http;
    StatusOr<std::unique_ptr<Dashboard>> started = Dashboard::Start(
        http, scheduler, [folder](std::uint64_t) { return folder; });
    if (!started.ok()) {
      scheduler.Shutdown();
      return started.status();
    }
    served = *std::move(started);
    if (extras->dashboard_started) extras->dashboard_started(served->url());
  }
  if (extras && (served || extras->status)) {
    ticker = std::thread([&] {
      for (int tick = 0; !done; ++tick) {
        if (served) scheduler.Tick();
        if (extras->status && tick % 2 == 0) {
          if (StatusOr<v1::ProjectStatus> s = scheduler.Get(project); s.ok()) extras->status(*s);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(125));
      }
    });
  }
  pool.ParallelFor(static_cast<std::size_t>(pool.size()), [&](std::size_t) {
    for (;;) {
      StatusOr<std::vector<LeasedTask>> tasks = LeaseAndWait(scheduler, worker);
      if (!tasks.ok()) return;  // the run is over
      std::vector<TaskOutcome> outcomes;
      for (const LeasedTask& t : *tasks) {
        if (t.replay_steps_per_frame > 0) {  // someone watching the dashboard asked for it
          TaskOutcome outcome{t.task_id, {}, 0.0, nullptr};
          outcome.replay = std::make_shared<const v1::Replay>(RecordTest(
              t.genome, t.options, t.task.seed, t.replay_steps_per_frame, "", &outcome.result));
          outcomes.push_back(std::move(outcome));
        } else {
          outcomes.push_back({t.task_id, Evaluate(t.genome, t.options, t.task.seed), 0.0, nullptr});
        }
      }
      scheduler.Submit(worker, std::move(outcomes));
    }
  });
  done = true;
  if (ticker.joinable()) ticker.join();
  if (served) served->Stop();
  ERO_ASSIGN_OR_RETURN(const v1::ProjectStatus status, scheduler.Get(project));
  if (status.state() == v1::PROJECT_FAILED) return InternalError(status.error());
  return summary;
}

}  // namespace ero
