// JSON for protobuf messages, the way every ERO file and command prints and reads it: proto
// field names, unknown fields rejected.
#pragma once

#include <string>
#include <string_view>

#include <google/protobuf/message.h>

#include "common/status/status.h"

namespace ero {

// `message` as JSON: indented when `pretty`, else on one line; `all_fields` prints fields
// that hold their default value too.
std::string ToJson(const google::protobuf::Message& message, bool pretty, bool all_fields = false);

// A number as JSON: the shortest text that reads back as the same double; null when not finite.
std::string JsonNumber(double value);
// A string as a JSON string literal.
std::string JsonString(std::string_view text);

// `message` as JSON a script can rely on (the commands' --json): every field present, at its
// default when unset (a message not set is null), 64-bit integers as numbers (not the strings
// of protobuf's JSON mapping), enumerations by name, non-finite numbers as null; proto field
// names; indented, or on one line (JSON lines) unless `pretty`. Ends with a newline.
std::string ToScriptJson(const google::protobuf::Message& message, bool pretty = true);

// Parses JSON into `message`; InvalidArgument with the parser's description (which names the
// field) for malformed text, an unknown field or a wrong type.
Status ParseJson(std::string_view json, google::protobuf::Message* message);

}  // namespace ero
