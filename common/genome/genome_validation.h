// Checks every rule a genome must satisfy before it is built or evolved: references, ranges
// (GenomeLimits) and the network invariants of 2.2.2. Errors name the offending field with the
// same path the JSON file uses, e.g. "nodes[2].size.x: must be in (0, 1], got 1.5".
#pragma once

#include "common/genome/genome.h"
#include "common/genome/genome_limits.h"
#include "common/status/status.h"

namespace ero {

// OK, or InvalidArgument naming the first rule `genome` breaks.
Status ValidateGenome(const Genome& genome, const GenomeLimits& limits = {});

// OK, or InvalidArgument for the first rule `network` breaks; `path` prefixes the message
// ("nodes[1].network"). `brain` selects the brain's port set.
Status ValidateNetwork(const NeuralNetwork& network, bool brain, const GenomeLimits& limits,
                             std::string_view path);

}  // namespace ero
