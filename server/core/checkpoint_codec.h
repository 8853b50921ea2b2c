// A project's checkpoint (ero.v1.ProjectCheckpoint, proto/ero/v1/checkpoint.proto) written from
// and read back into the project's state and the scheduler's progress, in one place for both
// directions. The results folder's sizes are the writer's to fill in.
#pragma once

#include "ero/v1/checkpoint.pb.h"
#include "server/project/project.h"
#include "server/scheduler/scheduler.h"

namespace ero {

// The checkpoint of `state` with `progress`; the sizes of the results files are left at 0.
v1::ProjectCheckpoint CheckpointOf(const ProjectState& state, const ProjectProgress& progress);

// The progress a checkpoint recorded (its project state is FromProto's, project_checkpoint.h).
ProjectProgress ProgressOf(const v1::ProjectCheckpoint& checkpoint);

}  // namespace ero
