#include "genome/genome_io.h"

#include <fmt/format.h>

#include <google/protobuf/util/json_util.h>

#include "genome/genome_proto.h"
#include "io/file.h"

namespace ero {

StatusOr<Genome> ParseGenomeJson(std::string_view json, const GenomeLimits& limits) {
  v1::Genome proto;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(json.data(), json.size()), &proto, options);
  if (!status.ok()) {
    return InvalidArgumentError(
        fmt::format("genome JSON: {}", std::string(status.message())));
  }
  return FromProto(proto, limits);
}

std::string GenomeToJson(const Genome& genome) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  std::string out;
  // Printing a well-formed message cannot fail.
  (void)google::protobuf::util::MessageToJsonString(ToProto(genome), &out, options);
  return out;
}

StatusOr<Genome> LoadGenomeFile(const std::filesystem::path& path,
                                      const GenomeLimits& limits) {
  StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) return text.status();
  StatusOr<Genome> genome = ParseGenomeJson(*text, limits);
  if (!genome.ok()) {
    return genome.status().WithPrefix(path.string());
  }
  return genome;
}

Status SaveGenomeFile(const std::filesystem::path& path, const Genome& genome) {
  return WriteTextFileAtomically(path, GenomeToJson(genome));
}

}  // namespace ero
