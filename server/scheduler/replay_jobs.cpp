#include "server/scheduler/replay_jobs.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace ero {

ReplayJobs::Job& ReplayJobs::Enqueue(LeasedTask task) {
  const std::uint64_t id = task.task_id;
  Job& job = jobs_[id];
  job.task = std::move(task);
  queue_.push_back(id);
  return job;
}

void ReplayJobs::Add(LeasedTask task, Callback done) { Enqueue(std::move(task)).done = std::move(done); }

void ReplayJobs::AddCheck(LeasedTask task, CheckCallback done) {
  Enqueue(std::move(task)).checked = std::move(done);
}

ReplayJobs::Due ReplayJobs::Job::Fail(Status why) {
  if (check()) {
    return [done = std::move(checked), why = std::move(why)] { done(why); };
  }
  return [done = std::move(done), why = std::move(why)] { done(why); };
}

std::optional<LeasedTask> ReplayJobs::Take(std::uint64_t worker, double now) {
  if (queue_.empty()) return std::nullopt;
  Job& job = jobs_.at(queue_.front());
  queue_.pop_front();
  job.leased = true;
  job.worker = worker;
  job.leased_at = job.heard = now;
  if (std::find(job.holders.begin(), job.holders.end(), worker) == job.holders.end()) {
    job.holders.push_back(worker);
  }
  return job.task;
}

bool ReplayJobs::Heartbeat(std::uint64_t task_id, std::uint64_t worker, double now) {
  const auto it = jobs_.find(task_id);
  if (it == jobs_.end()) return false;
  if (it->second.leased && it->second.worker == worker) it->second.heard = now;
  return true;
}

void ReplayJobs::Lose(std::map<std::uint64_t, Job>::iterator it, int max_attempts,
                      const char* why, std::vector<Due>& due) {
  Job& job = it->second;
  if (!job.leased) queue_.erase(std::remove(queue_.begin(), queue_.end(), it->first), queue_.end());
  job.leased = false;
  ++job.attempts;
  if (max_attempts > 0 && job.attempts >= max_attempts) {
    due.push_back(job.Fail(UnavailableError(fmt::format(
        "no {} after {} attempts: {}", job.check() ? "check" : "replay", job.attempts, why))));
    jobs_.erase(it);
    return;
  }
  queue_.push_front(it->first);
}

ReplayJobs::Taken ReplayJobs::Submit(TaskOutcome& outcome, std::uint64_t worker,
                                     int max_attempts, std::vector<Due>& due) {
  const auto it = jobs_.find(outcome.task_id);
  if (it == jobs_.end()) return Taken::kNotReplay;
  const std::vector<std::uint64_t>& holders = it->second.holders;
  if (std::find(holders.begin(), holders.end(), worker) == holders.end()) return Taken::kRefused;
  if (it->second.check()) {
    const EvaluationResult& result = outcome.result;
    if (!std::isfinite(result.fitness) || result.fitness < 0.0) {
      if (!it->second.leased || it->second.worker != worker) return Taken::kIgnored;
      Lose(it, max_attempts, "the worker returned a fitness no test gives", due);
      return Taken::kLost;
    }
    due.push_back([done = std::move(it->second.checked), result] { done(result); });
    if (!it->second.leased) {
      queue_.erase(std::remove(queue_.begin(), queue_.end(), it->first), queue_.end());
    }
    jobs_.erase(it);
    return Taken::kChecked;
  } else if (!outcome.replay) {
    // Only its holder now loses it; an earlier holder's late word changes nothing.
    if (!it->second.leased || it->second.worker != worker) return Taken::kIgnored;
    Lose(it, max_attempts,
         "the worker returned a result without a recording (is it older than the server?)", due);
    return Taken::kLost;
  } else {
    due.push_back([done = std::move(it->second.done), replay = *outcome.replay] { done(replay); });
  }
  if (!it->second.leased) {
    queue_.erase(std::remove(queue_.begin(), queue_.end(), it->first), queue_.end());
  }
  jobs_.erase(it);
  return Taken::kRecorded;
}

bool ReplayJobs::Release(std::uint64_t task_id, std::uint64_t worker) {
  const auto it = jobs_.find(task_id);
  if (it == jobs_.end() || !it->second.leased || it->second.worker != worker) return false;
  it->second.leased = false;
  queue_.push_front(task_id);
  return true;
}

void ReplayJobs::Expire(double now, double lease_seconds, double task_timeout, int max_attempts,
                        std::vector<Due>& due) {
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    const auto next = std::next(it);
    const Job& job = it->second;
    if (job.leased) {
      const bool timed_out = task_timeout > 0.0 && now - job.leased_at > task_timeout;
      if (timed_out || job.heard + lease_seconds <= now) {
        Lose(it, max_attempts,
             timed_out ? "the recording took too long" : "its lease ran out", due);
      }
    }
    it = next;
  }
}

void ReplayJobs::Cancel(std::uint64_t project, const Status& why, std::vector<Due>& due) {
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    if (project != 0 && it->second.task.project_id != project) {
      ++it;
      continue;
    }
    queue_.erase(std::remove(queue_.begin(), queue_.end(), it->first), queue_.end());
    due.push_back(it->second.Fail(why));
    it = jobs_.erase(it);
  }
}

int ReplayJobs::HeldBy(std::uint64_t worker) const {
  int held = 0;
  for (const auto& [id, job] : jobs_) held += job.leased && job.worker == worker ? 1 : 0;
  return held;
}

}  // namespace ero
