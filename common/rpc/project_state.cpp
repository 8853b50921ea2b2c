#include "common/rpc/project_state.h"

namespace ero {

std::string_view ProjectStateName(v1::ProjectState state) {
  switch (state) {
    case v1::PROJECT_RUNNING:
      return "running";
    case v1::PROJECT_PAUSED:
      return "paused";
    case v1::PROJECT_FINISHED:
      return "finished";
    case v1::PROJECT_FAILED:
      return "failed";
    case v1::PROJECT_REMOVED:
      return "removed";
    default:
      return "unknown";
  }
}

}  // namespace ero
