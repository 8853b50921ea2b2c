#include "common/spec/spec_text.h"

#include <fmt/format.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <regex>

#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/spec/spec_names.h"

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

// A parser's "no field named" error with the nearest field of that message suggested, and the
// fields listed when there are few.
std::string WithSuggestion(const std::string& error) {
  static const std::regex text_format(R"re(Message type "([\w.]+)" has no field named "(\w+)")re");
  static const std::regex json(R"re(^(\w+): Cannot find field)re");
  std::smatch m;
  std::string stripped = error;
  while (!stripped.empty() && (stripped.back() == '.' || stripped.back() == ' '))
    stripped.pop_back();
  std::vector<std::string> fields;
  std::string name;
  if (std::regex_search(error, m, text_format)) {
    const google::protobuf::Descriptor* message =
        google::protobuf::DescriptorPool::generated_pool()->FindMessageTypeByName(m[1]);
    if (!message) return error;
    for (int i = 0; i < message->field_count(); ++i) fields.push_back(message->field(i)->name());
    name = m[2];
  } else if (std::regex_search(error, m, json)) {
    // JSON does not say in which message: every field's name, as JSON writes it.
    fields = SpecFieldNames(/*json=*/true);
    name = m[1];
  } else {
    return error;
  }
  const std::string nearest = DidYouMean(name, fields);
  if (!nearest.empty()) return stripped + nearest;
  // A message of few fields: all of them.
  return m.size() == 3 && fields.size() <= 10
             ? fmt::format("{} (it has {})", stripped, OrList(fields))
             : error;
}

}  // namespace

StatusOr<v1::ProjectSpec> ParseSpec(std::string_view text) {
  v1::ProjectSpec spec;
  // JSON starts with '{', possibly after // or /* comments (text format comments use #).
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  const bool json = first != std::string_view::npos &&
                    (text[first] == '{' || text.substr(first, 2) == "//" ||
                     text.substr(first, 2) == "/*");
  if (json) {
    StatusOr<std::string> canonical = CanonicalEnumNames(StripJsonComments(text), true);
    if (!canonical.ok()) return canonical.status().WithPrefix("spec JSON");
    if (Status s = ParseJson(*canonical, &spec); !s.ok()) {
      return InvalidArgumentError(WithSuggestion(std::string(s.message()))).WithPrefix("spec JSON");
    }
    return spec;
  }
  StatusOr<std::string> canonical = CanonicalEnumNames(text, false);
  if (!canonical.ok()) return canonical.status().WithPrefix("spec");
  google::protobuf::TextFormat::Parser parser;
  FirstError errors;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(*canonical, &spec)) {
    return InvalidArgumentError(
        fmt::format("spec: {}", errors.text.empty() ? "malformed" : WithSuggestion(errors.text)));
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
