// Genome files: JSON in the protobuf JSON mapping of ero.v1.Genome (docs/genome.md).
#pragma once

#include <filesystem>
#include <string>

#include "common/genome/genome.h"
#include "common/genome/genome_limits.h"
#include "common/status/status.h"

namespace ero {

// Parses and validates a genome from JSON text. Unknown fields, malformed JSON and every rule of
// ValidateGenome are InvalidArgument errors that name the field.
StatusOr<Genome> ParseGenomeJson(std::string_view json, const GenomeLimits& limits = {});

// Pretty-printed JSON with the proto field names; ParseGenomeJson reads it back unchanged.
std::string GenomeToJson(const Genome& genome);

// Reads and parses a genome file; errors are prefixed with the path.
StatusOr<Genome> LoadGenomeFile(const std::filesystem::path& path,
                                      const GenomeLimits& limits = {});

// Writes `genome` as JSON to `path` (through a temporary file, so a crash leaves the old file).
Status SaveGenomeFile(const std::filesystem::path& path, const Genome& genome);

}  // namespace ero
