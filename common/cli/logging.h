// The binaries' logs (ero-server, ero-worker): spdlog on stderr, at `--log-level` (trace, debug,
// info, warn, error, critical, off), as text or, with `--log-format json`, one JSON object per
// line for a cluster's log collector: {"time": "2026-12-16T23:20:01.123Z", "level": "info",
// "logger": "ero-server", "message": "..."} (time in UTC, the message escaped).
#pragma once

#include <string>

#include "common/status/status.h"

namespace ero {

// InvalidArgument naming the flag and the valid values for an unknown format or level.
Status ConfigureLogging(const std::string& binary, const std::string& format,
                        const std::string& level);

}  // namespace ero
