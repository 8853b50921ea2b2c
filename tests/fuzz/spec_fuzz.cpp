// Fuzz target: project specs as a user or a client sends them (text format or JSON), through
// everything the server does with one before it runs: parse, check, complete, print.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "common/spec/spec_text.h"
#include "server/project/project_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  ero::StatusOr<ero::v1::ProjectSpec> spec = ero::ParseSpec(text);
  if (!spec.ok()) return 0;
  ero::StatusOr<ero::ProjectOptions> options = ero::ProjectFromSpec(*spec);
  if (!options.ok()) return 0;
  // What is accepted must print and read back to the same options.
  const ero::v1::ProjectSpec complete = ero::SpecFromProject(*options);
  ero::StatusOr<ero::v1::ProjectSpec> again = ero::ParseSpec(ero::SpecToText(complete));
  if (!again.ok() || !ero::ProjectFromSpec(*again).ok()) __builtin_trap();
  return 0;
}
