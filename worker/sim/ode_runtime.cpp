#include "worker/sim/ode_runtime.h"

#include <cstdarg>
#include <cstdio>
#include <mutex>

#include <ode/ode.h>

namespace ero {
namespace {

thread_local std::uint32_t t_seed = 0;

// Releases ODE's data for a thread when it exits.
struct OdeThreadData {
  OdeThreadData() { dAllocateODEDataForThread(dAllocateMaskAll); }
  ~OdeThreadData() { dCleanupODEAllDataForThread(); }
};

// dSetErrorHandler / dSetDebugHandler: turn ODE's fatal reports into exceptions.
void ThrowOdeError(int errnum, const char* message, va_list ap) {
  char text[512];
  std::vsnprintf(text, sizeof(text), message, ap);
  char full[600];
  std::snprintf(full, sizeof(full), "ODE error %d: %s", errnum, text);
  throw OdeError(full);
}

void IgnoreOdeMessage(int, const char*, va_list) {}

}  // namespace

void EnsureOdeInitialized() {
  static std::once_flag once;
  std::call_once(once, [] {
    dInitODE2(0);
    dSetErrorHandler(&ThrowOdeError);
    dSetDebugHandler(&ThrowOdeError);
    dSetMessageHandler(&IgnoreOdeMessage);
  });
}

void EnsureOdeThreadData() {
  EnsureOdeInitialized();
  thread_local OdeThreadData data;
}

std::uint32_t OdeThreadSeed() { return t_seed; }
void SetOdeThreadSeed(std::uint32_t seed) { t_seed = seed; }

}  // namespace ero

// Interposed ODE random numbers: the same linear congruential generator as ODE's misc.cpp, with
// a thread-local seed. libode's dRandInt and QuickStep reach these through the PLT.
extern "C" {

unsigned long dRand() {
  ero::t_seed = 1664525u * ero::t_seed + 1013904223u;
  return ero::t_seed;
}

unsigned long dRandGetSeed() { return ero::t_seed; }

void dRandSetSeed(unsigned long s) { ero::t_seed = static_cast<std::uint32_t>(s); }

}  // extern "C"
