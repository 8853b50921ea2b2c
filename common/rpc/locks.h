// gRPC's locks are abseil's (absl::Mutex). Debian builds abseil without NDEBUG, so each Lock of
// each absl::Mutex runs abseil's debug deadlock check: it records the lock order in one graph for
// the whole process, behind one global lock, which costs four times the lock itself (60 ns against
// 255 ns a pair on this machine) and serialises every thread that takes any lock. Release builds of
// abseil skip the check; every binary that serves or makes gRPC calls turns it off at its start,
// so our builds behave as those (docs/performance.md, "Dispatch through one server").
#pragma once

namespace ero {

// Call once at the start of main, before any thread is started.
void UseReleaseLockChecks();

}  // namespace ero
