#include "worker/sim/ode_runtime.h"

#include <barrier>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <ode/ode.h>

namespace ero {
namespace {

// Draws through libode's own dRandInt, which calls dRand through the PLT.
std::vector<int> Draws(std::uint32_t seed, int count) {
  SetOdeThreadSeed(seed);
  std::vector<int> out(count);
  for (int& x : out) x = dRandInt(1000);
  return out;
}

TEST(OdeRuntimeTest, SolverRandomNumbersFollowTheThreadSeed) {
  EnsureOdeThreadData();
  EXPECT_EQ(Draws(42, 1000), Draws(42, 1000));
  EXPECT_NE(Draws(42, 1000), Draws(43, 1000));
  dRandSetSeed(7);
  EXPECT_EQ(OdeThreadSeed(), 7u);
  EXPECT_EQ(dRandGetSeed(), 7ul);
}

TEST(OdeRuntimeTest, ThreadsDrawingAtOnceDoNotDisturbEachOther) {
  // With ODE's shared global seed the two sequences would interleave and differ.
  const std::vector<int> expected = Draws(99, 200000);
  std::vector<int> results[2];
  std::barrier start(2);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      EnsureOdeThreadData();
      start.arrive_and_wait();
      results[t] = Draws(99, 200000);
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(results[0], expected);
  EXPECT_EQ(results[1], expected);
}

TEST(OdeRuntimeTest, OdeFailuresThrowInsteadOfAborting) {
  EnsureOdeInitialized();
  dVector3 zero = {0.0, 0.0, 0.0, 0.0};
  EXPECT_THROW(dNormalize3(zero), OdeError);
  // ODE carries on working afterwards.
  dVector3 v = {3.0, 0.0, 4.0, 0.0};
  dNormalize3(v);
  EXPECT_DOUBLE_EQ(v[0], 0.6);
}

}  // namespace
}  // namespace ero
