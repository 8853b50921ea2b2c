// Ctrl-C and SIGTERM for the commands that run projects here (`ero run`, `ero experiment`):
// the first signal sets a flag that the run polls, stopping it with its state kept; a second
// one ends the process at once (the state of the last finished generation is kept as well).
#pragma once

#include <atomic>

namespace ero {

// Installs the handlers (once) and returns the flag they set.
const std::atomic<bool>* CatchInterrupts();

}  // namespace ero
