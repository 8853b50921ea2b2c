// An exclusive lock on a directory for the life of a process (issue 12: two servers on one
// data dir corrupt each other): a `lock` file inside it, held with flock(2) and naming the
// holder's pid. The kernel drops the lock when the holder exits, however it exits (kill -9
// included), so a stale file never blocks the next start.
#pragma once

#include <filesystem>
#include <string>

#include "common/status/status.h"

namespace ero {

class DirectoryLock {
 public:
  // Takes the lock on `dir` (which must exist), or FailedPrecondition naming `what` (e.g.
  // "--data-dir /srv/ero") and the pid that holds it.
  static StatusOr<DirectoryLock> Acquire(const std::filesystem::path& dir, const std::string& what);

  DirectoryLock() = default;
  DirectoryLock(DirectoryLock&& other) noexcept;
  DirectoryLock& operator=(DirectoryLock&& other) noexcept;
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;
  ~DirectoryLock();

  bool held() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

}  // namespace ero
