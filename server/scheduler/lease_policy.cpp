#include "server/scheduler/lease_policy.h"

#include <algorithm>

namespace ero {

int FairPick(const std::vector<ProjectLoad>& projects) {
  int pick = -1;
  for (int i = 0; i < static_cast<int>(projects.size()); ++i) {
    const ProjectLoad& p = projects[static_cast<std::size_t>(i)];
    if (pick < 0) {
      pick = i;
      continue;
    }
    const ProjectLoad& best = projects[static_cast<std::size_t>(pick)];
    if (p.in_flight < best.in_flight ||
        (p.in_flight == best.in_flight && p.last_served < best.last_served)) {
      pick = i;
    }
  }
  return pick;
}

int StragglerPick(const std::vector<LeasedTaskView>& tasks, std::uint64_t asking, double now,
                  const BackupPolicy& policy) {
  int pick = -1;
  for (int i = 0; i < static_cast<int>(tasks.size()); ++i) {
    const LeasedTaskView& t = tasks[static_cast<std::size_t>(i)];
    const double due = std::max(policy.min_seconds, policy.factor * t.mean_wall);
    const bool alive = now - t.heard <= 2.0 * policy.heartbeat_seconds + 1.0;
    if (t.has_backup || t.worker == asking || t.attempts > 0 || !alive ||
        now - t.leased_at <= due) {
      continue;
    }
    if (pick < 0 || t.leased_at < tasks[static_cast<std::size_t>(pick)].leased_at) pick = i;
  }
  return pick;
}

}  // namespace ero
