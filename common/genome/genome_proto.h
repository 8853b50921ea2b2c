// Conversion between the domain Genome and its file/wire form ero.v1.Genome.
#pragma once

#include "common/genome/genome.h"
#include "common/genome/genome_limits.h"
#include "common/status/status.h"
#include "ero/v1/genome.pb.h"

namespace ero {

// A vector in and out of its proto form.
v1::Vec3 ToProto(const Eigen::Vector3d& v);
Eigen::Vector3d FromProto(const v1::Vec3& v);

// The proto form of `genome`. Never fails.
v1::Genome ToProto(const Genome& genome);
// ... written into `out` (empty), which may live on an arena (the server's lease responses).
void ToProto(const Genome& genome, v1::Genome& out);

// The domain form of `proto`, validated against `limits`; InvalidArgument naming the field
// otherwise (an unset enum, an out-of-range value, a dangling reference, ...).
StatusOr<Genome> FromProto(const v1::Genome& proto, const GenomeLimits& limits = {});

}  // namespace ero
