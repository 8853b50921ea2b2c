// Fuzz target: a genome's packed wire form (common/genome/genome_packed.h), as a worker reads it
// from a task. The input is an edit script applied to the packed bytes of a real genome (the
// examples/creatures files, packed at the first call), so that most inputs are near a valid
// form: byte 0 picks the genome, then every three bytes (position high, position low, value)
// overwrite a byte, and a byte left over cuts the form there. Whatever the bytes, reading must
// not crash; what it accepts keeps the genome rules and packs and reads back to itself.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/genome/genome_io.h"
#include "common/genome/genome_packed.h"
#include "common/genome/genome_validation.h"

namespace {

std::vector<std::string> PackedExamples() {
  std::vector<std::string> packed;
  for (const auto& entry : std::filesystem::directory_iterator(ERO_CREATURES_DIR)) {
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    const ero::StatusOr<ero::Genome> genome = ero::ParseGenomeJson(text.str());
    if (genome.ok()) packed.push_back(ero::PackGenome(*genome));
  }
  if (packed.empty()) __builtin_trap();  // (the examples are there and valid)
  return packed;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::string> examples = PackedExamples();
  if (size == 0) return 0;
  std::string bytes = examples[data[0] % examples.size()];
  std::size_t i = 1;
  for (; i + 3 <= size; i += 3) {
    const std::size_t at = ((static_cast<std::size_t>(data[i]) << 8) | data[i + 1]) % bytes.size();
    bytes[at] = static_cast<char>(data[i + 2]);
  }
  if (i < size) bytes.resize(data[i] % (bytes.size() + 1));
  const ero::StatusOr<ero::Genome> genome = ero::UnpackGenome(bytes);
  if (!genome.ok()) return 0;
  if (!ero::ValidateGenome(*genome).ok()) __builtin_trap();
  const ero::StatusOr<ero::Genome> again = ero::UnpackGenome(ero::PackGenome(*genome));
  if (!again.ok() || !(*again == *genome)) __builtin_trap();
  return 0;
}
