#include "server/core/checkpoint_codec.h"

#include "server/project/project_checkpoint.h"

namespace ero {

v1::ProjectCheckpoint CheckpointOf(const ProjectState& state, const ProjectProgress& progress) {
  v1::ProjectCheckpoint checkpoint;
  checkpoint.set_format(1);
  *checkpoint.mutable_project() = ToProto(state);
  checkpoint.set_tasks_generated(static_cast<std::uint64_t>(progress.tasks_generated));
  checkpoint.set_tasks_finished(static_cast<std::uint64_t>(progress.tasks_finished));
  checkpoint.set_tasks_carried(static_cast<std::uint64_t>(progress.tasks_carried));
  checkpoint.set_simulating_seconds(progress.simulating);
  checkpoint.set_runtime_seconds(progress.runtime);
  for (const v1::GenerationStats& g : progress.history) *checkpoint.add_history() = g;
  for (const v1::ActivitySample& a : progress.activity) *checkpoint.add_activity() = a;
  return checkpoint;
}

ProjectProgress ProgressOf(const v1::ProjectCheckpoint& checkpoint) {
  ProjectProgress progress;
  progress.tasks_generated = static_cast<long>(checkpoint.tasks_generated());
  progress.tasks_finished = static_cast<long>(checkpoint.tasks_finished());
  progress.tasks_carried = static_cast<long>(checkpoint.tasks_carried());
  progress.simulating = checkpoint.simulating_seconds();
  progress.runtime = checkpoint.runtime_seconds();
  progress.history.assign(checkpoint.history().begin(), checkpoint.history().end());
  progress.activity.assign(checkpoint.activity().begin(), checkpoint.activity().end());
  return progress;
}

}  // namespace ero
