// A project's state (ero.v1.ProjectState) as the server's logs and the client's tables say it.
#pragma once

#include <string_view>

#include "ero/v1/service.pb.h"

namespace ero {

// "running", "paused", "finished", "failed", "removed": for messages and tables.
std::string_view ProjectStateName(v1::ProjectState state);

}  // namespace ero
