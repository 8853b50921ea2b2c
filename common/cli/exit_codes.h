// The exit codes of `ero`, `ero-server` and `ero-worker`, one table for all three (README,
// "Exit codes"; SystemTest.ExitCodesAreTheDocumentedOnes holds every binary to it).
#pragma once

#include <string>

#include "common/status/status.h"

namespace ero::exit_code {

inline constexpr int kOk = 0;
// A wrong, unknown or missing flag or argument, or a flag's value out of its range.
inline constexpr int kUsage = 1;
// A file or folder given that cannot be read or used: a spec, genome, replay, token or TLS file
// that is missing or invalid, a results folder holding something else.
inline constexpr int kBadInput = 2;
// The server cannot be reached, or it refused this client's credentials (token, TLS).
inline constexpr int kUnreachable = 3;
inline constexpr int kNoProject = 4;      // the server has no such project
inline constexpr int kRefused = 5;        // the server refused the request (it says why)
inline constexpr int kServerError = 6;    // any other server error; a watched project failed
inline constexpr int kNotReproduced = 7;  // a replay gave another fitness than the recorded
inline constexpr int kRunFailed = 8;      // a run stopped on an error (a disk full, a file changed)
inline constexpr int kCannotStart = 9;    // a server's port or data dir is in use
inline constexpr int kInterrupted = 130;  // SIGINT/SIGTERM: the state is kept, run again to go on

// The code of a problem with what was given: one naming a flag ("--env: ...") is a usage
// error, unless the flag names a file or folder (a bad input then, as any other).
inline int OfInput(const Status& status) {
  const std::string& m = status.message();
  if (m.rfind("--", 0) != 0) return kBadInput;
  if (m.rfind("--tls-cert and --tls-key:", 0) == 0) return kUsage;  // one given without the other
  for (const char* file_flag :
       {"--project", "--trajectory", "--replay", "--out", "--token-file", "--tls-",
        "--client-token-file", "--worker-token-file", "--data-dir", "--http: cannot use the TLS"}) {
    if (m.rfind(file_flag, 0) == 0) return kBadInput;
  }
  return kUsage;
}

}  // namespace ero::exit_code
