// One leased task run on an ero-worker's simulation thread: decoded, evaluated (or its test
// recorded, for a replay task) and answered with its result and wall time.
#pragma once

#include <atomic>

#include "ero/v1/service.pb.h"

namespace ero {

// With `stop` set by another thread while it runs, the evaluation ends early and the result is
// incomplete: the caller drops it (worker/sim/evaluation.h). A replay task is never stopped.
// Fault injection for the reliability tests (docs/reliability.md): with
// ERO_FAULT_CRASH_TASK=GENERATION:INDIVIDUAL set, the process aborts when it is given that task,
// as a worker would that a poison genome crashes.
v1::TaskResult RunTask(const v1::Task& task, const std::atomic<bool>* stop = nullptr);

}  // namespace ero
