#include "server/scheduler/replay_jobs.h"

#include <algorithm>

#include <fmt/format.h>

namespace ero {

void ReplayJobs::Add(LeasedTask task, Callback done) {
  const std::uint64_t id = task.task_id;
  Job& job = jobs_[id];
  job.task = std::move(task);
  job.done = std::move(done);
  queue_.push_back(id);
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
    due.emplace_back(std::move(job.done),
                     UnavailableError(fmt::format("no replay after {} attempts: {}",
                                                  job.attempts, why)));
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
  if (!outcome.replay) {
    // Only its holder now loses it; an earlier holder's late word changes nothing.
    if (!it->second.leased || it->second.worker != worker) return Taken::kIgnored;
    Lose(it, max_attempts,
         "the worker returned a result without a recording (is it older than the server?)", due);
    return Taken::kLost;
  }
  v1::Replay replay = *outcome.replay;
  due.emplace_back(std::move(it->second.done), std::move(replay));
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
    due.emplace_back(std::move(it->second.done), why);
    it = jobs_.erase(it);
  }
}

int ReplayJobs::HeldBy(std::uint64_t worker) const {
  int held = 0;
  for (const auto& [id, job] : jobs_) held += job.leased && job.worker == worker ? 1 : 0;
  return held;
}

}  // namespace ero
