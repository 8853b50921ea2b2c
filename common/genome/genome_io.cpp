#include "common/genome/genome_io.h"

#include "common/genome/genome_proto.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"

namespace ero {

StatusOr<Genome> ParseGenomeJson(std::string_view json, const GenomeLimits& limits) {
  v1::Genome proto;
  if (Status s = ParseJson(json, &proto); !s.ok()) return s.WithPrefix("genome JSON");
  return FromProto(proto, limits);
}

std::string GenomeToJson(const Genome& genome) { return ToJson(ToProto(genome), true); }

StatusOr<Genome> LoadGenomeFile(const std::filesystem::path& path,
                                      const GenomeLimits& limits) {
  ERO_ASSIGN_OR_RETURN(std::string text, ReadTextFile(path));
  StatusOr<Genome> genome = ParseGenomeJson(text, limits);
  if (!genome.ok()) {
    return genome.status().WithPrefix(path.string());
  }
  return genome;
}

Status SaveGenomeFile(const std::filesystem::path& path, const Genome& genome) {
  return WriteTextFileAtomically(path, GenomeToJson(genome));
}

}  // namespace ero
