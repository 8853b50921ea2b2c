#include "common/io/file.h"

#include <fcntl.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include <fmt/format.h>

namespace ero {

StatusOr<std::string> ReadTextFile(const std::filesystem::path& path,
                                         std::size_t max_bytes) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    if (std::filesystem::is_directory(path, ec)) {
      return InvalidArgumentError(fmt::format("{}: a folder, not a file", path.string()));
    }
    if (std::filesystem::exists(path, ec)) {
      return InvalidArgumentError(fmt::format("{}: not a regular file", path.string()));
    }
    return NotFoundError(fmt::format("{}: no such file", path.string()));
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return FailedPreconditionError(fmt::format("{}: {}", path.string(), ec.message()));
  if (size > max_bytes) {
    return FailedPreconditionError(
        fmt::format("{}: {} bytes, more than the limit of {}", path.string(), size, max_bytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return FailedPreconditionError(fmt::format("{}: cannot be read", path.string()));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Status SyncPath(const std::filesystem::path& path, bool directory) {
  const int fd = ::open(path.c_str(), O_RDONLY | (directory ? O_DIRECTORY : 0));
  if (fd < 0) return DataLossError(fmt::format("{}: cannot be opened to sync", path.string()));
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) return DataLossError(fmt::format("{}: fsync failed", path.string()));
  return Status::Ok();
}

Status WriteTextFileAtomically(const std::filesystem::path& path, std::string_view text) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return FailedPreconditionError(fmt::format("{}: cannot write", tmp.string()));
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) return DataLossError(fmt::format("{}: write failed", tmp.string()));
  }
  // The bytes on disk before the name points at them: a crash leaves the old file or the new.
  ERO_RETURN_IF_ERROR(SyncPath(tmp));
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return FailedPreconditionError(fmt::format("{}: {}", path.string(), ec.message()));
  return Status::Ok();
}

}  // namespace ero
