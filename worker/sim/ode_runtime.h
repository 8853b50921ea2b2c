// Process- and thread-level set-up of the Open Dynamics Engine.
//
// ODE's QuickStep solver reorders constraints with dRand(), whose seed is one global shared by
// all threads: two simulations stepping at once would perturb each other and results would
// depend on the number of threads. ode_random.cpp interposes dRand/dRandGetSeed/dRandSetSeed
// (libode calls them through the PLT) with a thread-local seed, and every Simulation restores
// its own seed around each step, so each run is deterministic on its own (docs/physics.md).
#pragma once

#include <cstdint>
#include <stdexcept>

namespace ero {

// ODE reports internal errors and failed assertions (for instance a NaN in a body's state)
// through handlers that abort the process by default (and ODE aborts or exits anyway if a
// handler returns). ERO's handlers throw OdeError instead, so a broken simulation ends that run,
// not the worker; ODE's informational messages are dropped.
class OdeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Initialises ODE once per process and installs the handlers (thread-safe, idempotent).
void EnsureOdeInitialized();

// Allocates ODE's per-thread data for the calling thread on first use (idempotent), and
// releases it when the thread exits.
void EnsureOdeThreadData();

// The calling thread's dRand() seed (what libode's QuickStep uses on this thread).
std::uint32_t OdeThreadSeed();
void SetOdeThreadSeed(std::uint32_t seed);

}  // namespace ero
