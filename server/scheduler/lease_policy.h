// Which task a worker asking for work gets (thesis 2.3.1): pure functions of what the scheduler
// knows, with no state and no clock of their own, so that they are tested on their own.
//
// Fair share: the project with the fewest tasks in flight, and among equals the one served least
// recently, so that projects share the workers evenly whatever their sizes and one worker thread
// alternates between projects.
//
// Stragglers: when nothing is queued anywhere, an idle worker gets a copy of the task leased
// longest, once it has run `factor` times its generation's mean task time (and at least
// `min_seconds`), if its holder is alive (heard from within two heartbeats) and it never failed
// (a copy of a task that crashes its worker would crash another). The first result wins.
#pragma once

#include <cstdint>
#include <vector>

namespace ero {

// A project that has a task queued for the asking worker.
struct ProjectLoad {
  int in_flight = 0;
  std::uint64_t last_served = 0;  // a sequence number; larger is more recent
};

// The index of the project to serve, or -1 for none; ties go to the first.
int FairPick(const std::vector<ProjectLoad>& projects);

// A leased task, as the straggler policy sees it.
struct LeasedTaskView {
  double leased_at = 0.0;
  double heard = 0.0;          // the lease or the holder's last heartbeat
  std::uint64_t worker = 0;    // its holder
  bool has_backup = false;     // a copy is out already
  int attempts = 0;            // lost so far
  double mean_wall = 0.0;      // its generation's mean task time so far
};

struct BackupPolicy {
  double factor = 3.0;
  double min_seconds = 1.0;
  double heartbeat_seconds = 10.0;
};

// The index of the task whose copy `asking` should run now, or -1; ties go to the first.
int StragglerPick(const std::vector<LeasedTaskView>& tasks, std::uint64_t asking, double now,
                  const BackupPolicy& policy);

}  // namespace ero
