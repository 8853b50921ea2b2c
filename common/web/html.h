// The pieces every ERO page is made of: escaping, base64 of packed floats, and the error
// collector the browser tests read (docs/replay.md, "Testing the page"). Pure functions.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <google/protobuf/repeated_field.h>

#include "common/io/proto_json.h"

namespace ero::web {

// `text` made safe inside an HTML <script> element (no "</" can close it).
std::string ScriptSafe(std::string_view text);

// `text` with &, <, >, " escaped, for HTML text and attribute values.
std::string HtmlEscape(std::string_view text);

// Base64 of `size` bytes.
std::string Base64(const void* data, std::size_t size);

// The floats' little-endian float32 bytes in base64, as the browser's Float32Array reads them.
std::string PackedFloats(const google::protobuf::RepeatedField<float>& values);
std::string PackedFloats(const std::vector<float>& values);

// JSON numbers and strings, as every ERO file writes them (common/io/proto_json.h).
using ::ero::JsonNumber;
using ::ero::JsonString;

// The first script of a page: it keeps every error and console.error in window.eroErrors.
std::string_view ErrorCollectorScript();

// A page up to its <body class="`body_class`">: doctype, <title>`title` - ERO</title>, our style
// sheet and the error collector. The three pages start with it.
std::string PageStart(std::string_view title, std::string_view body_class);

// `<script>` elements holding each of `scripts`.
std::string InlineScripts(const std::vector<std::string_view>& scripts);

}  // namespace ero::web
