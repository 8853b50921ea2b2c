// A genome's packed wire form (issue 16, goal 6): what the server sends a worker for each task
// (ero.v1.Task.packed_genome) instead of the ero.v1.Genome message. The same genome in about
// two thirds of the message's bytes, written straight from the domain form (no message tree to
// build, size and free), and read back exactly: every double's bits, every marking, every flag.
//
// The format (version 1): a version byte (1), then little-endian varints and raw IEEE doubles:
//
//   genome     = root:varint, nodes:count{node}, connections:count{connection}, brain:network
//   node       = marking:varint, size:f64 f64 f64, joint:byte, recursive_limit:varint, network
//   connection = marking:varint, source:varint, target:varint,
//                parent anchor:f64 f64, child anchor:f64 f64, rotation:f64 f64 f64,
//                flags:byte (1 terminal, 2 4 8 reflect x y z, 16 scale follows), [scale:f64]
//   network    = neurons:count{marking:varint, byte (function | 4 when bias follows), [bias:f64]},
//                connections:count{source:endpoint, target:endpoint, [input:varint], weight:f64}
//   endpoint   = byte (kind | 16 disabled (on the source) | 32 input follows (on the target)),
//                index:varint
//
// Reading checks the form (every count within the limits and the bytes left, every enum in
// range, varints of 5 bytes at most, no unknown flag, nothing cut short or left over) and then
// the genome rules, like FromProto.
#pragma once

#include <string>
#include <string_view>

#include "common/genome/genome.h"
#include "common/genome/genome_limits.h"
#include "common/status/status.h"

namespace ero {

inline constexpr unsigned char kPackedGenomeVersion = 1;

// `genome` appended to `out` in the packed form. Never fails.
void PackGenome(const Genome& genome, std::string& out);
std::string PackGenome(const Genome& genome);

// The genome in `bytes`, validated against `limits`; InvalidArgument naming the byte and what
// was read there when the form is broken, or the field when a genome rule is.
StatusOr<Genome> UnpackGenome(std::string_view bytes, const GenomeLimits& limits = {});

}  // namespace ero
