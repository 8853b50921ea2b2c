#include "common/rpc/version.h"

#include <fmt/format.h>

#include "common/rpc/task_codec.h"

namespace ero {

std::string VersionLine(std::string_view program) {
  return fmt::format("{} {} (protocol {})", program, ERO_VERSION, kProtocolVersion);
}

}  // namespace ero
