// The Scheduler's integration checks (EvaluationPlan::check, docs/physics.md): each finished
// generation's best tested again at the check's finer integration, as side tasks that go first
// in line (replay_jobs.h), while the next generation is evaluated. The report goes to the
// project's sink; a project whose last generation is done finishes once its checks are.
#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "server/scheduler/scheduler.h"
#include "server/scheduler/scheduler_entry.h"

namespace ero {
namespace {

// Whether two requests test the same thing (and so score the same): the learning seed counts
// only where something learns.
bool SameTest(const CheckRequest& a, const CheckRequest& b, bool learning) {
  return a.seed.physics == b.seed.physics && (!learning || a.seed.learning == b.seed.learning) &&
         a.genome == b.genome;
}

// The report of a check for `request`, another generation's best that is the same test as the
// one `made` reports.
CheckReport Repeated(const CheckReport& made, const CheckRequest& request,
                     const RunCheckOptions& options) {
  CheckReport report = made;
  report.generation = request.generation;
  report.id = request.id;
  report.fitness = request.fitness;
  report.alarm =
      report.checked && report.robust_fitness < (1.0 - options.alarm_loss) * report.fitness;
  report.repeated = true;
  return report;
}

}  // namespace

void Scheduler::RequestCheckLocked(const std::shared_ptr<Entry>& e, CheckRequest request,
                                   Deferred& deferred) {
  if (e->check_options.empty() || e->checks.count(request.generation)) return;
  bool learning = false;
  for (const auto& options : e->check_options) learning |= options->learning.enabled;
  if (e->last_check && e->last_checked && SameTest(*e->last_checked, request, learning)) {
    ReportCheckLocked(e, Repeated(*e->last_check, request, e->check), deferred);
    return;
  }
  // (The same test still in flight: reported with it.)
  for (auto& [generation, pending] : e->checks) {
    if (SameTest(pending.request, request, learning)) {
      pending.followers.push_back(std::move(request));
      return;
    }
  }
  const std::size_t environments = e->check_options.size();
  Entry::PendingCheck& pending = e->checks[request.generation];
  pending.fitness.assign(environments, 0.0);
  pending.missing = static_cast<int>(environments);
  auto genome = std::make_shared<const Genome>(request.genome);
  const std::weak_ptr<Entry> weak = e;
  for (std::size_t env = 0; env < environments; ++env) {
    LeasedTask task;
    task.task_id = next_task_++;
    task.project_id = e->id;
    task.task.generation = request.generation;
    task.task.environment = static_cast<int>(env);
    task.task.seed = TaskSeed(request.seed, env);
    task.shared_genome = genome;
    task.options = e->check_options[env];
    task.evaluation = e->check_wire[env];
    const int generation = request.generation;
    replays_.AddCheck(std::move(task),
                      [this, weak, generation, env](StatusOr<EvaluationResult> result) {
                        CheckDone(weak, generation, static_cast<int>(env), std::move(result));
                      });
  }
  pending.request = std::move(request);
  ServeWaitersLocked(deferred);
}

void Scheduler::CheckDone(const std::weak_ptr<Entry>& weak, int generation, int environment,
                          StatusOr<EvaluationResult> result) {
  const std::shared_ptr<Entry> e = weak.lock();
  if (!e) return;
  Deferred deferred;
  {
    std::lock_guard lock(mutex_);
    const auto it = e->checks.find(generation);
    // (A check cut off by a stop is made again at the next start: UncheckedGenerations.)
    if (e->removed || shutdown_ || it == e->checks.end()) return;
    Entry::PendingCheck& pending = it->second;
    if (result.ok()) {
      pending.fitness[static_cast<std::size_t>(environment)] = result->fitness;
    } else if (pending.error.empty()) {
      pending.error = std::string(result.status().message());
    }
    if (--pending.missing > 0) return;
    CheckReport report;
    report.generation = generation;
    report.id = pending.request.id;
    report.fitness = pending.request.fitness;
    report.substeps = e->check.substeps;
    report.checked = pending.error.empty();
    report.error = pending.error;
    if (report.checked) {
      report.robust_fitness = pending.fitness.front();
      for (double f : pending.fitness) report.robust_fitness = std::min(report.robust_fitness, f);
      report.alarm = report.robust_fitness < (1.0 - e->check.alarm_loss) * report.fitness;
      e->last_check = report;
      e->last_checked = pending.request;
    }
    std::vector<CheckReport> reports = {report};
    for (const CheckRequest& follower : pending.followers) {
      reports.push_back(Repeated(report, follower, e->check));
    }
    e->checks.erase(it);
    for (CheckReport& r : reports) ReportCheckLocked(e, std::move(r), deferred);
  }
  RunDeferred(deferred);
}

void Scheduler::ReportCheckLocked(const std::shared_ptr<Entry>& e, CheckReport report,
                                  Deferred& deferred) {
  if (report.alarm && !report.repeated) {  // (one alarm a best, however long it stays best)
    ++e->alarms;
    e->last_alarm = fmt::format(
        "generation {}'s best (id {}) keeps {:.0f} % of its fitness at {} ODE steps per step "
        "({:.4g} of {:.4g}): the 60 Hz step's error, not swimming",
        report.generation, report.id, 100.0 * KeptShare(report), report.substeps,
        report.robust_fitness, report.fitness);
  }
  if (report.alarm && !report.repeated) NotifyLocked(*e, deferred, {});
  // The project waiting for its checks finishes once the sink has the last report.
  ++e->reports_in_flight;
  deferred.calls.push_back([this, e, report = std::move(report)] {
    // (A report the sink cannot write is its to log: the check reports on the run, it is no
    // part of it, and the run goes on.)
    if (e->sink) (void)e->sink->OnCheck(report);
    Deferred finished;
    {
      std::lock_guard lock(mutex_);
      --e->reports_in_flight;
      FinishCheckedLocked(e, finished);
    }
    RunDeferred(finished);
  });
}

bool Scheduler::ChecksDoneLocked(const Entry& e) const {
  return e.checks.empty() && e.reports_in_flight == 0;
}

void Scheduler::FinishCheckedLocked(const std::shared_ptr<Entry>& e, Deferred& deferred) {
  if (!e->finish_when_checked || !ChecksDoneLocked(*e) || e->removed) return;
  e->finish_when_checked = false;
  e->state = v1::PROJECT_FINISHED;
  e->ended = Now();
  StateChangedLocked(e, deferred);
  NotifyLocked(*e, deferred, {});
}

}  // namespace ero
