// Fuzz target: genome files (JSON), through parsing, the genome rules, phenotype construction
// and the validity test — everything before a simulation.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "common/genome/genome_io.h"
#include "common/genome/genome_packed.h"
#include "common/genome/genome_proto.h"
#include "common/phenotype/phenotype.h"
#include "common/phenotype/validity.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view json(reinterpret_cast<const char*>(data), size);
  ero::StatusOr<ero::Genome> genome = ero::ParseGenomeJson(json);
  if (!genome.ok()) return 0;
  // An accepted genome survives its proto form and its packed wire form, and builds.
  if (!ero::FromProto(ero::ToProto(*genome)).ok()) __builtin_trap();
  const ero::StatusOr<ero::Genome> unpacked = ero::UnpackGenome(ero::PackGenome(*genome));
  if (!unpacked.ok() || !(*unpacked == *genome)) __builtin_trap();
  const ero::Phenotype phenotype = ero::BuildPhenotype(*genome, 40);
  (void)ero::TestValidity(phenotype);
  return 0;
}
