// A project's state between generations in its checkpoint form (ero.v1.SavedProject) and back.
#pragma once

#include "common/genome/genome_limits.h"
#include "common/status/status.h"
#include "ero/v1/checkpoint.pb.h"
#include "server/project/project.h"

namespace ero {

v1::SavedProject ToProto(const ProjectState& state);

// DataLoss naming the part (as "population[3].genome: ...") when the checkpoint does not hold a
// state a project could go on from: genomes outside `limits`, species members out of range.
StatusOr<ProjectState> FromProto(const v1::SavedProject& proto, const GenomeLimits& limits);

}  // namespace ero
