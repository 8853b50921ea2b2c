#include "server/scheduler/lease_policy.h"

#include <gtest/gtest.h>

namespace ero {
namespace {

TEST(LeasePolicyTest, FairPickServesTheProjectWithFewestInFlightThenTheLeastRecent) {
  EXPECT_EQ(FairPick({}), -1);
  EXPECT_EQ(FairPick({{3, 1}}), 0);
  EXPECT_EQ(FairPick({{3, 1}, {2, 9}, {4, 0}}), 1);  // fewest in flight wins over recency
  EXPECT_EQ(FairPick({{2, 7}, {2, 5}, {2, 6}}), 1);  // among equals, served least recently
  EXPECT_EQ(FairPick({{2, 5}, {2, 5}}), 0);          // a full tie: the first
}

TEST(LeasePolicyTest, FairPickAlternatesBetweenProjectsOfAnySize) {
  // Two projects, one worker thread: each lease goes to the other project in turn.
  std::vector<ProjectLoad> projects = {{0, 0}, {0, 0}};
  std::uint64_t sequence = 0;
  std::vector<int> picks;
  for (int i = 0; i < 6; ++i) {
    const int p = FairPick(projects);
    picks.push_back(p);
    projects[static_cast<std::size_t>(p)].last_served = ++sequence;
  }
  EXPECT_EQ(picks, (std::vector<int>{0, 1, 0, 1, 0, 1}));
}

LeasedTaskView Leased(double leased_at, std::uint64_t worker, double mean = 1.0) {
  LeasedTaskView t;
  t.leased_at = leased_at;
  t.heard = 100.0;
  t.worker = worker;
  t.mean_wall = mean;
  return t;
}

TEST(LeasePolicyTest, StragglerPickCopiesTheTaskLeasedLongestOnceItIsDue) {
  const BackupPolicy policy{3.0, 1.0, 10.0};
  // Due after max(1, 3 × mean) seconds: at now = 100, leased at 90 with a mean of 2 s (due 6 s).
  EXPECT_EQ(StragglerPick({Leased(96.0, 1, 2.0)}, 9, 100.0, policy), -1);  // 4 s: not yet
  EXPECT_EQ(StragglerPick({Leased(90.0, 1, 2.0)}, 9, 100.0, policy), 0);
  // The longest leased of those due.
  EXPECT_EQ(StragglerPick({Leased(95.0, 1), Leased(80.0, 2), Leased(85.0, 3)}, 9, 100.0, policy), 1);
  // The minimum of 1 s holds when the mean is tiny.
  EXPECT_EQ(StragglerPick({Leased(99.5, 1, 0.01)}, 9, 100.0, policy), -1);
}

TEST(LeasePolicyTest, StragglerPickSkipsWhatACopyWouldNotHelp) {
  const BackupPolicy policy{3.0, 1.0, 10.0};
  LeasedTaskView own = Leased(50.0, 9);  // the asking worker's own task
  LeasedTaskView copied = Leased(50.0, 1);
  copied.has_backup = true;
  LeasedTaskView failed = Leased(50.0, 2);
  failed.attempts = 1;  // it crashed a worker once: a copy could crash another
  LeasedTaskView silent = Leased(50.0, 3);
  silent.heard = 100.0 - 21.5;  // not heard from within two heartbeats (and a second)
  EXPECT_EQ(StragglerPick({own, copied, failed, silent}, 9, 100.0, policy), -1);
  silent.heard = 100.0 - 20.5;
  EXPECT_EQ(StragglerPick({own, copied, failed, silent}, 9, 100.0, policy), 3);
}

}  // namespace
}  // namespace ero
