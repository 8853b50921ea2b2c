// What `--version` prints for each binary: ERO's release (the project version in CMakeLists.txt)
// and the wire protocol it speaks (task_codec.h), e.g. "ero-worker 0.1.0 (protocol 1)".
#pragma once

#include <string>
#include <string_view>

namespace ero {

std::string VersionLine(std::string_view program);

}  // namespace ero
