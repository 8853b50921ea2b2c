// Whole-file reads and atomic writes, with errors that name the path.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "common/status/status.h"

namespace ero {

// Reads a whole file of at most `max_bytes`. NotFound / FailedPrecondition otherwise.
StatusOr<std::string> ReadTextFile(const std::filesystem::path& path,
                                         std::size_t max_bytes = 64u << 20);

// Flushes a file, or a folder's entries, to the disk (fsync). DataLoss naming the path.
Status SyncPath(const std::filesystem::path& path, bool directory = false);

// Writes `text` to `path` atomically (temporary file in the same folder, then rename), so a
// crash leaves either the old file or the new one.
Status WriteTextFileAtomically(const std::filesystem::path& path, std::string_view text);

}  // namespace ero
