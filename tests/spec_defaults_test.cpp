// A spec's defaults are written in three places: the C++ options structs (what runs),
// proto/ero/v1/spec.proto's comments (what a user reads) and examples/defaults.txtpb (every field
// of an empty spec, as `ero run` writes the spec as run). These tests hold the three together.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <google/protobuf/descriptor.h>

#include "common/spec/spec_text.h"
#include "server/project/project_spec.h"
#include "tests/test_files.h"

namespace ero {
namespace {

namespace fs = std::filesystem;
using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

// The spec an empty one means, every default filled in (empty when the defaults are refused).
std::string CxxDefaults() {
  const StatusOr<ProjectOptions> options = ProjectFromSpec(v1::ProjectSpec{});
  EXPECT_TRUE(options.ok()) << options.status().message();
  return options.ok() ? SpecToText(SpecFromProject(*options)) : std::string();
}

TEST(SpecDefaultsTest, TheGoldenFileHoldsTheCxxDefaults) {
  const fs::path golden = fs::path(ERO_SOURCE_DIR) / "examples" / "defaults.txtpb";
  const StatusOr<v1::ProjectSpec> spec = LoadSpecFile(golden);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  const std::string actual = CxxDefaults();
  EXPECT_EQ(SpecToText(*spec), actual)
      << "examples/defaults.txtpb (its comments kept) should hold:\n" << actual;
}

// The message of `spec` at the first path that reaches one of type `type` (the first element
// of a repeated field), or null.
const Message* Find(const Message& from, const Descriptor* type) {
  if (from.GetDescriptor() == type) return &from;
  const Reflection* r = from.GetReflection();
  const Descriptor* d = from.GetDescriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) continue;
    const Message* child = nullptr;
    if (f->is_repeated()) {
      if (r->FieldSize(from, f) > 0) child = &r->GetRepeatedMessage(from, f, 0);
    } else {
      child = &r->GetMessage(from, f);
    }
    if (child) {
      if (const Message* found = Find(*child, type)) return found;
    }
  }
  return nullptr;
}

double NumberOf(const Message& m, const FieldDescriptor* f) {
  const Reflection* r = m.GetReflection();
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      return r->GetDouble(m, f);
    case FieldDescriptor::CPPTYPE_FLOAT:
      return r->GetFloat(m, f);
    case FieldDescriptor::CPPTYPE_INT32:
      return r->GetInt32(m, f);
    case FieldDescriptor::CPPTYPE_UINT32:
      return r->GetUInt32(m, f);
    case FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(r->GetInt64(m, f));
    case FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(r->GetUInt64(m, f));
    case FieldDescriptor::CPPTYPE_BOOL:
      return r->GetBool(m, f) ? 1.0 : 0.0;
    default:
      return std::nan("");
  }
}

// Every `optional` scalar field of spec.proto whose comment starts with a value ("300",
// "default 1", "0.1 (4.2.3)", "false", "0: unlimited"): message, field, the value as written.
struct Commented {
  std::string message, field, value;
  int line = 0;
};

std::vector<Commented> CommentedDefaults() {
  const std::string proto = proc::Read(fs::path(ERO_SOURCE_DIR) / "proto/ero/v1/spec.proto");
  static const std::regex open(R"(^\s*(message|enum|oneof)\s+(\w+)\s*\{)");
  static const std::regex field(
      R"(^\s*optional\s+(double|float|int32|uint32|int64|uint64|bool)\s+(\w+)\s*=\s*\d+;\s*//\s*(.*)$)");
  static const std::regex value(R"(^(?:default\s+)?(true|false|-?[0-9]+(?:\.[0-9]+)?(?:e[-+]?[0-9]+)?)(?![.0-9])(.*)$)");
  std::vector<Commented> out;
  std::vector<std::string> scopes;  // "message X" / "enum Y"
  std::istringstream lines(proto);
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    std::smatch m;
    if (std::regex_search(line, m, open)) {
      scopes.push_back(m[1].str() == "message" ? m[2].str() : std::string());
      continue;
    }
    if (line.find('}') != std::string::npos && line.find('{') == std::string::npos) {
      if (!scopes.empty()) scopes.pop_back();
      continue;
    }
    if (scopes.empty() || scopes.back().empty() || !std::regex_search(line, m, field)) continue;
    const std::string comment = m[3];
    std::smatch v;
    if (!std::regex_search(comment, v, value)) continue;
    // A section number ("3.3: …"; "4.3.2" does not match) is no value; "0: unlimited" is.
    if (v[2].str().starts_with(":") && v[1].str().find('.') != std::string::npos) continue;
    out.push_back({scopes.back(), m[2], v[1], number});
  }
  return out;
}

TEST(SpecDefaultsTest, TheProtoCommentsGiveTheCxxDefaults) {
  const StatusOr<v1::ProjectSpec> parsed = ParseSpec(CxxDefaults());
  ASSERT_TRUE(parsed.ok()) << parsed.status().message();
  const v1::ProjectSpec& defaults = *parsed;
  const std::vector<Commented> commented = CommentedDefaults();
  EXPECT_GT(commented.size(), 40u) << "the comments' defaults were not found";
  const google::protobuf::DescriptorPool* pool = google::protobuf::DescriptorPool::generated_pool();
  std::vector<std::string> wrong;
  for (const Commented& c : commented) {
    const Descriptor* type = pool->FindMessageTypeByName("ero.v1." + c.message);
    ASSERT_NE(type, nullptr) << c.message;
    const Message* at = Find(defaults, type);
    ASSERT_NE(at, nullptr) << c.message << " is not reached from a default spec";
    const FieldDescriptor* f = type->FindFieldByName(c.field);
    ASSERT_NE(f, nullptr) << c.message << "." << c.field;
    const double written = c.value == "true" ? 1.0 : c.value == "false" ? 0.0 : std::stod(c.value);
    const double actual = NumberOf(*at, f);
    if (!(std::abs(written - actual) <= 1e-9 * std::max(1.0, std::abs(actual)))) {
      wrong.push_back("spec.proto:" + std::to_string(c.line) + ": " + c.message + "." + c.field +
                      ": the comment says " + c.value + ", the default is " +
                      fmt::format("{:.12g}", actual));
    }
  }
  std::string all;
  for (const std::string& w : wrong) all += w + "\n";
  EXPECT_TRUE(wrong.empty()) << all;
}

}  // namespace
}  // namespace ero
