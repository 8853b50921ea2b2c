#include "common/spec/spec_text.h"

#include <fmt/format.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include "common/io/file.h"
#include "common/io/proto_json.h"

namespace ero {
namespace {

// Removes // and /* */ comments outside JSON strings.
std::string StripJsonComments(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) {
        out += text[++i];
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
      out += c;
    } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '/') {
      while (i < text.size() && text[i] != '\n') ++i;
      out += '\n';
    } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '*') {
      i += 2;
      while (i + 1 < text.size() && !(text[i] == '*' && text[i + 1] == '/')) {
        if (text[i] == '\n') out += '\n';  // keep line numbers
        ++i;
      }
      ++i;
    } else {
      out += c;
    }
  }
  return out;
}

// Collects the text-format parser's first error with its position.
class FirstError : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, google::protobuf::io::ColumnNumber column,
                const std::string& message) override {
    if (text.empty()) text = fmt::format("line {}, column {}: {}", line + 1, column + 1, message);
  }
  std::string text;
};

}  // namespace

StatusOr<v1::ProjectSpec> ParseSpec(std::string_view text) {
  v1::ProjectSpec spec;
  // JSON starts with '{', possibly after // or /* comments (text format comments use #).
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  const bool json = first != std::string_view::npos &&
                    (text[first] == '{' || text.substr(first, 2) == "//" ||
                     text.substr(first, 2) == "/*");
  if (json) {
    if (Status s = ParseJson(StripJsonComments(text), &spec); !s.ok()) {
      return s.WithPrefix("spec JSON");
    }
    return spec;
  }
  google::protobuf::TextFormat::Parser parser;
  FirstError errors;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(std::string(text), &spec)) {
    return InvalidArgumentError(fmt::format("spec: {}", errors.text.empty() ? "malformed" : errors.text));
  }
  return spec;
}

StatusOr<v1::ProjectSpec> LoadSpecFile(const std::filesystem::path& path) {
  ERO_ASSIGN_OR_RETURN(std::string text, ReadTextFile(path, 1u << 20));
  StatusOr<v1::ProjectSpec> spec = ParseSpec(text);
  if (!spec.ok()) return spec.status().WithPrefix(path.string());
  return spec;
}

std::string SpecToText(const v1::ProjectSpec& spec) {
  std::string out;
  google::protobuf::TextFormat::PrintToString(spec, &out);
  return out;
}

}  // namespace ero
