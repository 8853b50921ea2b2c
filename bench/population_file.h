// The genomes of a population file a run wrote (final_population.json: ero.v1.PopulationRecord),
// for the benchmarks that measure on real evolved creatures.
#pragma once

#include <string>
#include <vector>

#include "common/genome/genome.h"
#include "common/genome/genome_proto.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "ero/v1/results.pb.h"

namespace ero::bench {

// The genomes that read back (at most `limit`); empty when the file is missing or no
// population, and then `error`, if given, says why.
inline std::vector<Genome> LoadPopulationGenomes(const std::string& path,
                                                 std::size_t limit = static_cast<std::size_t>(-1),
                                                 std::string* error = nullptr) {
  std::vector<Genome> genomes;
  if (path.empty()) return genomes;
  const StatusOr<std::string> text = ReadTextFile(path);
  v1::PopulationRecord record;
  const Status parsed = text.ok() ? ParseJson(*text, &record) : text.status();
  if (!parsed.ok()) {
    if (error) *error = std::string(parsed.message());
    return genomes;
  }
  for (const auto& individual : record.individuals()) {
    if (genomes.size() == limit) break;
    StatusOr<Genome> genome = FromProto(individual.genome());
    if (genome.ok()) genomes.push_back(*std::move(genome));
  }
  return genomes;
}

}  // namespace ero::bench
