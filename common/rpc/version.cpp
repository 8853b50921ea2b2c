#include "common/rpc/version.h"

#include <fmt/format.h>

#include "common/rpc/task_codec.h"

namespace ero {

std::string VersionLine(std::string_view program) {
  return fmt::format("{} {} (commit {}, protocol {})", program, ReleaseVersion(), GitCommit(),
                     kProtocolVersion);
}

std::string_view ReleaseVersion() { return ERO_VERSION; }
// GitCommit(): generated at every build (cmake/git_commit.cmake).

}  // namespace ero
