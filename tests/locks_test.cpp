// common/rpc/locks.h: abseil's debug lock-order checks, on in Debian's build, off once a program
// calls UseReleaseLockChecks (every ero binary does, first thing). Each case runs in a fresh
// process (a death test, re-executed), so the order the tests run in changes nothing.
#include "common/rpc/locks.h"

#include <absl/synchronization/mutex.h>
#include <gtest/gtest.h>

#include <cstdlib>

namespace ero {
namespace {

// Takes two locks in one order, then in the other: no deadlock (one thread), but a cycle in the
// order abseil records, which its debug check reports and aborts on.
void TakeLocksInBothOrders() {
  absl::Mutex a;
  absl::Mutex b;
  a.Lock();
  b.Lock();
  b.Unlock();
  a.Unlock();
  b.Lock();
  a.Lock();
  a.Unlock();
  b.Unlock();
}

class LocksTest : public ::testing::Test {
 protected:
  void SetUp() override { GTEST_FLAG_SET(death_test_style, "threadsafe"); }
};

// What the call is for: this machine's abseil checks every lock's order unless told not to.
TEST_F(LocksTest, DebiansAbseilChecksTheLockOrderByDefault) {
  EXPECT_DEATH(TakeLocksInBothOrders(), "Potential Mutex deadlock");
}

TEST_F(LocksTest, UseReleaseLockChecksTurnsTheCheckOff) {
  EXPECT_EXIT(
      {
        UseReleaseLockChecks();
        TakeLocksInBothOrders();
        std::exit(0);
      },
      ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace ero
