#include "common/spec/spec_names.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <map>

#include "ero/v1/spec.pb.h"

namespace ero {
namespace {

namespace pb = google::protobuf;

// Lowercase, - for _.
std::string Folded(std::string_view name) {
  std::string out(name);
  for (char& c : out)
    c = c == '_' ? '-' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// The command line's short names: (enum's full name, short name, value's own name).
struct ShortName {
  const char* type;
  const char* name;
  const char* value;
};
constexpr ShortName kShortNames[] = {
    {"ero.v1.ProjectSpec.Algorithm", "neat", "HIERARCHICAL_NEAT"},
    {"ero.v1.ProjectSpec.Algorithm", "ga", "STANDARD_GA"},
    {"ero.v1.ProjectSpec.Algorithm", "random", "RANDOM_SEARCH"},
};

bool IsUnspecified(const pb::EnumValueDescriptor& value) {
  return value.number() == 0 && value.name().size() > 12 &&
         value.name().compare(value.name().size() - 12, 12, "_UNSPECIFIED") == 0;
}

std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// Every name `type` accepts, folded, with its value: the short ones and the values' own.
std::vector<std::pair<std::string, int>> Spellings(const pb::EnumDescriptor& type) {
  std::vector<std::pair<std::string, int>> spellings;
  for (const ShortName& s : kShortNames) {
    if (type.full_name() == s.type)
      spellings.emplace_back(s.name, type.FindValueByName(s.value)->number());
  }
  for (int i = 0; i < type.value_count(); ++i) {
    spellings.emplace_back(Folded(type.value(i)->name()), type.value(i)->number());
  }
  return spellings;
}

// Every enumeration field under `message`, by name (a name that two different enumerations
// share would be ambiguous: none does, EnumNamesTest holds it).
void CollectEnumFields(const pb::Descriptor& message,
                       std::map<std::string, const pb::EnumDescriptor*>& fields,
                       std::vector<const pb::Descriptor*>& seen) {
  if (std::find(seen.begin(), seen.end(), &message) != seen.end()) return;
  seen.push_back(&message);
  for (int i = 0; i < message.field_count(); ++i) {
    const pb::FieldDescriptor& field = *message.field(i);
    if (field.enum_type()) {
      fields.emplace(field.name(), field.enum_type());
      fields.emplace(field.json_name(), field.enum_type());  // JSON's initialPopulation
    }
    if (field.message_type()) CollectEnumFields(*field.message_type(), fields, seen);
  }
}

const std::map<std::string, const pb::EnumDescriptor*>& SpecEnumFields() {
  static const auto* fields = [] {
    auto* map = new std::map<std::string, const pb::EnumDescriptor*>();
    std::vector<const pb::Descriptor*> seen;
    CollectEnumFields(*v1::ProjectSpec::descriptor(), *map, seen);
    return map;
  }();
  return *fields;
}

// A small scanner of a spec's text: where each enumeration value is, so that it can be
// rewritten. Comments (# in text format; JSON's are gone already) and strings are skipped.
class EnumScanner {
 public:
  EnumScanner(std::string_view text, bool json) : text_(text), json_(json) {}

  StatusOr<std::string> Run() {
    while (i_ < text_.size()) {
      const char c = text_[i_];
      if (!json_ && c == '#') {
        while (i_ < text_.size() && text_[i_] != '\n') Copy();
      } else if (c == '"' || c == '\'') {
        const std::string word = String();
        if (json_) ERO_RETURN_IF_ERROR(MaybeField(word));
      } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
        const std::string word = Word();
        if (!json_) ERO_RETURN_IF_ERROR(MaybeField(word));
      } else {
        Copy();
      }
    }
    return out_;
  }

 private:
  void Copy() {
    if (text_[i_] == '\n') {
      ++line_;
      line_start_ = i_ + 1;
    }
    out_ += text_[i_++];
  }
  void Blanks() {
    while (i_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[i_]))) Copy();
  }
  // A quoted string, copied; its contents returned.
  std::string String() {
    const char quote = text_[i_];
    std::string contents;
    Copy();
    while (i_ < text_.size() && text_[i_] != quote && text_[i_] != '\n') {
      if (text_[i_] == '\\' && i_ + 1 < text_.size()) {
        contents += text_[i_];
        Copy();
      }
      contents += text_[i_];
      Copy();
    }
    if (i_ < text_.size() && text_[i_] == quote) Copy();
    return contents;
  }
  std::string Word() {
    std::string word;
    while (i_ < text_.size() &&
           (std::isalnum(static_cast<unsigned char>(text_[i_])) || text_[i_] == '_')) {
      word += text_[i_];
      Copy();
    }
    return word;
  }
  // After a field's name: for an enumeration field, its value (or [values]) rewritten.
  Status MaybeField(const std::string& name) {
    const auto it = SpecEnumFields().find(name);
    if (it == SpecEnumFields().end()) return Status::Ok();
    while (i_ < text_.size() && (text_[i_] == ' ' || text_[i_] == '\t')) Copy();
    if (i_ >= text_.size() || text_[i_] != ':') return Status::Ok();
    Copy();
    Blanks();
    if (i_ < text_.size() && text_[i_] == '[') {
      Copy();
      for (;;) {
        Blanks();
        if (i_ >= text_.size() || text_[i_] == ']') break;
        ERO_RETURN_IF_ERROR(Value(name, *it->second));
        Blanks();
        if (i_ < text_.size() && text_[i_] == ',')
          Copy();
        else
          break;
      }
      return Status::Ok();
    }
    return Value(name, *it->second);
  }
  // One value: a name (text format), a quoted name (JSON) or a number, left to the parser.
  Status Value(const std::string& field, const pb::EnumDescriptor& type) {
    const bool quoted = i_ < text_.size() && text_[i_] == '"';
    const std::size_t start = i_;
    const int line = line_;
    const std::size_t column = i_ - line_start_ + 1;
    std::size_t end = i_ + (quoted ? 1 : 0);
    while (end < text_.size() && (std::isalnum(static_cast<unsigned char>(text_[end])) ||
                                  text_[end] == '_' || text_[end] == '-')) {
      ++end;
    }
    const std::string name(text_.substr(start + (quoted ? 1 : 0), end - start - (quoted ? 1 : 0)));
    if (quoted && (end >= text_.size() || text_[end] != '"')) return Status::Ok();
    if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0])) || name[0] == '-' ||
        (json_ && !quoted && name == "null")) {
      while (i_ < end) Copy();  // a number, or JSON's null: the parser's
      return Status::Ok();
    }
    StatusOr<int> value = EnumByName(type, name);
    if (!value.ok()) {
      return InvalidArgumentError(
          fmt::format("line {}, column {}: {}: {}", line, column, field, value.status().message()));
    }
    out_ += quoted ? "\"" + type.FindValueByNumber(*value)->name() + "\""
                   : type.FindValueByNumber(*value)->name();
    i_ = end + (quoted ? 1 : 0);
    return Status::Ok();
  }

  std::string_view text_;
  bool json_;
  std::size_t i_ = 0;
  int line_ = 1;
  std::size_t line_start_ = 0;
  std::string out_;
};

}  // namespace

std::string OrList(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  }
  return out;
}

std::string NearestName(std::string_view name, const std::vector<std::string>& candidates) {
  const std::string folded = Folded(name);
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(1, folded.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = EditDistance(folded, Folded(c));
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

std::string DidYouMean(std::string_view name, const std::vector<std::string>& candidates) {
  const std::string nearest = NearestName(name, candidates);
  return nearest.empty() ? "" : fmt::format("; did you mean '{}'?", nearest);
}

std::string EnumChoices(const pb::EnumDescriptor& type) {
  std::vector<std::string> names;
  for (const ShortName& s : kShortNames) {
    if (type.full_name() == s.type) names.push_back(s.name);
  }
  if (names.empty()) {
    for (int i = 0; i < type.value_count(); ++i) {
      if (!IsUnspecified(*type.value(i))) names.push_back(Folded(type.value(i)->name()));
    }
  }
  return OrList(names);
}

StatusOr<int> EnumByName(const pb::EnumDescriptor& type, std::string_view name,
                         std::string_view noun) {
  const std::string folded = Folded(name);
  std::vector<std::string> all;
  for (const auto& [spelling, number] : Spellings(type)) {
    if (spelling == folded) return number;
    all.push_back(spelling);
  }
  return InvalidArgumentError(fmt::format("unknown {} '{}' (choose {}{})", noun, name,
                                          EnumChoices(type), DidYouMean(name, all)));
}

std::vector<std::string> SpecFieldNames(bool json) {
  std::vector<std::string> names;
  std::vector<const pb::Descriptor*> queue{v1::ProjectSpec::descriptor()};
  for (std::size_t next = 0; next < queue.size(); ++next) {
    for (int i = 0; i < queue[next]->field_count(); ++i) {
      const pb::FieldDescriptor& field = *queue[next]->field(i);
      names.push_back(json ? field.json_name() : field.name());
      const pb::Descriptor* inner = field.message_type();
      if (inner && std::find(queue.begin(), queue.end(), inner) == queue.end())
        queue.push_back(inner);
    }
  }
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  return names;
}

StatusOr<std::string> CanonicalEnumNames(std::string_view text, bool json) {
  return EnumScanner(text, json).Run();
}

}  // namespace ero
