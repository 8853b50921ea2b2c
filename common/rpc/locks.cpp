#include "common/rpc/locks.h"

#include <absl/synchronization/mutex.h>

namespace ero {

void UseReleaseLockChecks() {
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
}

}  // namespace ero
