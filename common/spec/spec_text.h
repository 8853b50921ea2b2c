// A spec file's text: the ero.v1.ProjectSpec message (proto/ero/v1/spec.proto) in protobuf text
// format or JSON, as users write it and the results folder keeps it. Checking the values is
// server/project/project_spec.h's job.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "common/status/status.h"
#include "ero/v1/spec.pb.h"

namespace ero {

// Parses a spec in protobuf text format (# comments) or, when the text starts with '{', JSON
// (// and /* */ comments allowed). Unknown fields and malformed text are InvalidArgument
// errors naming the line and the field.
StatusOr<v1::ProjectSpec> ParseSpec(std::string_view text);

// Reads and parses a spec file; errors are prefixed with the path.
StatusOr<v1::ProjectSpec> LoadSpecFile(const std::filesystem::path& path);

// The text format of a spec, for the results folder.
std::string SpecToText(const v1::ProjectSpec& spec);

}  // namespace ero
