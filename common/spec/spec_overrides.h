// A spec file with the command line's overrides (`--generations`, `--population`, `--seed`,
// `--algorithm`), as `ero run` and `ero submit` take them.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "common/status/status.h"
#include "ero/v1/spec.pb.h"

namespace ero {

struct SpecOverrides {
  std::optional<int> generations;
  std::optional<int> population;
  std::optional<std::uint64_t> seed;
  std::string algorithm;  // neat, ga (which also starts from random creatures) or random; empty: the spec's
};

// InvalidArgument naming the flag when an override is out of range or unknown: a usage error.
Status CheckOverrides(const SpecOverrides& overrides);
// Applies them to `spec`.
Status ApplyOverrides(const SpecOverrides& overrides, v1::ProjectSpec* spec);

// Reads the spec and applies the overrides (checked first); errors name the file or the flag.
StatusOr<v1::ProjectSpec> LoadSpecWithOverrides(const std::string& path,
                                                const SpecOverrides& overrides);

}  // namespace ero
