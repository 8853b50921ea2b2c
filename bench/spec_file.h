// A project's options from a spec file, for the benchmarks that evaluate with a spec's settings.
#pragma once

#include <string>

#include "common/spec/spec_text.h"
#include "server/project/project_spec.h"

namespace ero::bench {

inline StatusOr<ProjectOptions> LoadProject(const std::string& spec_path) {
  const StatusOr<v1::ProjectSpec> spec = LoadSpecFile(spec_path);
  if (!spec.ok()) return spec.status();
  return ProjectFromSpec(*spec);
}

}  // namespace ero::bench
