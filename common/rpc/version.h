// What `--version` prints for each binary: ERO's release (the project version in CMakeLists.txt)
// the git commit it was built from (with "-modified" for uncommitted changes) and the wire protocol
// it speaks (task_codec.h), e.g. "ero-worker 0.1.0 (commit 60eb22af4b1f, protocol 2)".
#pragma once

#include <string>
#include <string_view>

namespace ero {

std::string VersionLine(std::string_view program);
// Its parts: "0.1.0", and "853bf46a1c2e" (or "…-modified", or "unknown").
std::string_view ReleaseVersion();
std::string_view GitCommit();

}  // namespace ero
