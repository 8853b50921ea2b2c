// Issue 14's one vocabulary: every enumeration of a spec is accepted in its own spelling and the
// command line's (any case, - or _), in text format and JSON; every wrong name lists the valid
// ones, at its own line and column, and a near miss is suggested.
#include "common/spec/spec_names.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "common/spec/spec_overrides.h"
#include "common/spec/spec_text.h"
#include "ero/v1/spec.pb.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace pb = google::protobuf;

// Every enumeration field under ProjectSpec with the path of messages to it.
struct EnumField {
  std::vector<const pb::FieldDescriptor*> path;  // the messages, then the field
};

void Collect(const pb::Descriptor& message, std::vector<const pb::FieldDescriptor*> path,
             std::vector<EnumField>& out, std::set<const pb::Descriptor*>& seen) {
  if (!seen.insert(&message).second) return;
  for (int i = 0; i < message.field_count(); ++i) {
    const pb::FieldDescriptor* field = message.field(i);
    std::vector<const pb::FieldDescriptor*> here = path;
    here.push_back(field);
    if (field->enum_type()) out.push_back({here});
    if (field->message_type()) Collect(*field->message_type(), here, out, seen);
  }
}

std::vector<EnumField> EnumFields() {
  std::vector<EnumField> fields;
  std::set<const pb::Descriptor*> seen;
  Collect(*v1::ProjectSpec::descriptor(), {}, fields, seen);
  return fields;
}

// "a { b { field: VALUE } }" and its JSON.
std::string Text(const EnumField& f, const std::string& value) {
  std::string text;
  for (std::size_t i = 0; i + 1 < f.path.size(); ++i) text += f.path[i]->name() + " { ";
  text += f.path.back()->name() + ": " + value;
  for (std::size_t i = 0; i + 1 < f.path.size(); ++i) text += " }";
  return text;
}
std::string Json(const EnumField& f, const std::string& value) {
  std::string json;
  for (std::size_t i = 0; i + 1 < f.path.size(); ++i) {
    json += "{\"" + f.path[i]->json_name() + "\": " + (f.path[i]->is_repeated() ? "[" : "");
  }
  json += "{\"" + f.path.back()->json_name() + "\": \"" + value + "\"}";
  for (std::size_t i = 0; i + 1 < f.path.size(); ++i) {
    json += std::string(f.path[i]->is_repeated() ? "]" : "") + "}";
  }
  return json;
}

// The value the parsed spec holds in the field.
int Parsed(const v1::ProjectSpec& spec, const EnumField& f) {
  const pb::Message* m = &spec;
  for (std::size_t i = 0; i + 1 < f.path.size(); ++i) {
    const pb::Reflection* r = m->GetReflection();
    m = f.path[i]->is_repeated() ? &r->GetRepeatedMessage(*m, f.path[i], 0)
                                 : &r->GetMessage(*m, f.path[i]);
  }
  const pb::Reflection* r = m->GetReflection();
  return f.path.back()->is_repeated() ? r->GetRepeatedEnumValue(*m, f.path.back(), 0)
                                      : r->GetEnumValue(*m, f.path.back());
}

std::string Lower(std::string s) {
  for (char& c : s) c = c == '_' ? '-' : static_cast<char>(std::tolower(c));
  return s;
}

TEST(SpecNamesTest, EveryEnumerationIsAcceptedInBothSpellingsInTextAndJson) {
  const std::vector<EnumField> fields = EnumFields();
  ASSERT_GE(fields.size(), 5u);  // algorithm, initial_population, objective, fitness, functions
  int checked = 0;
  for (const EnumField& f : fields) {
    const pb::EnumDescriptor& type = *f.path.back()->enum_type();
    for (int v = 0; v < type.value_count(); ++v) {
      const pb::EnumValueDescriptor& value = *type.value(v);
      for (const std::string& spelling : {value.name(), Lower(value.name())}) {
        const StatusOr<v1::ProjectSpec> text = ParseSpec(Text(f, spelling));
        ASSERT_TRUE(text.ok()) << Text(f, spelling) << ": " << text.status().message();
        EXPECT_EQ(Parsed(*text, f), value.number()) << Text(f, spelling);
        const StatusOr<v1::ProjectSpec> json = ParseSpec(Json(f, spelling));
        ASSERT_TRUE(json.ok()) << Json(f, spelling) << ": " << json.status().message();
        EXPECT_EQ(Parsed(*json, f), value.number()) << Json(f, spelling);
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 30);
  // The command line's short names, in specs too.
  for (const auto& [name, algorithm] :
       std::map<std::string, int>{{"neat", v1::ProjectSpec::HIERARCHICAL_NEAT},
                                  {"GA", v1::ProjectSpec::STANDARD_GA},
                                  {"random", v1::ProjectSpec::RANDOM_SEARCH}}) {
    const StatusOr<v1::ProjectSpec> spec = ParseSpec("algorithm: " + name);
    ASSERT_TRUE(spec.ok()) << name;
    EXPECT_EQ(spec->algorithm(), algorithm) << name;
  }
}

TEST(SpecNamesTest, EveryWrongNameListsTheValidOnesWhereItIs) {
  for (const EnumField& f : EnumFields()) {
    const pb::EnumDescriptor& type = *f.path.back()->enum_type();
    const std::string text = "name: \"x\"\n" + Text(f, "bogus_name");
    const StatusOr<v1::ProjectSpec> spec = ParseSpec(text);
    ASSERT_FALSE(spec.ok()) << text;
    const std::size_t column = text.find("bogus_name") - text.find('\n');
    EXPECT_THAT(
        std::string(spec.status().message()),
        HasSubstr("line 2, column " + std::to_string(column) + ": " + f.path.back()->name() +
                  ": unknown value 'bogus_name' (choose " + EnumChoices(type) + ")"))
        << text;
    const StatusOr<v1::ProjectSpec> json = ParseSpec(Json(f, "bogus_name"));
    ASSERT_FALSE(json.ok());
    EXPECT_THAT(std::string(json.status().message()), HasSubstr("(choose " + EnumChoices(type)));
  }
  EXPECT_EQ(EnumChoices(*v1::ProjectSpec::Algorithm_descriptor()), "neat, ga or random");
  EXPECT_EQ(EnumChoices(*v1::EvaluationSpec::Fitness_descriptor()), "distance, speed or target");
}

TEST(SpecNamesTest, ANearMissIsSuggested) {
  StatusOr<v1::ProjectSpec> spec = ParseSpec("algorithm: nat");
  ASSERT_FALSE(spec.ok());
  EXPECT_THAT(std::string(spec.status().message()),
              HasSubstr("line 1, column 12: algorithm: unknown value 'nat' (choose neat, ga or "
                        "random; did you mean 'neat'?)"));
  spec = ParseSpec("algorithm: annealing");
  EXPECT_THAT(std::string(spec.status().message()), Not(HasSubstr("did you mean")));
  spec = ParseSpec("populaton_size: 3");
  EXPECT_THAT(std::string(spec.status().message()),
              HasSubstr("no field named \"populaton_size\"; did you mean 'population_size'?"));
  spec = ParseSpec("evaluation { zzzzzz: 1 }");
  EXPECT_THAT(std::string(spec.status().message()),
              HasSubstr("(it has seconds, fitness, environments, physics, watchdog, validity, "
                        "learning or check)"));
  spec = ParseSpec(R"({"populatonSize": 3})");
  EXPECT_THAT(std::string(spec.status().message()),
              HasSubstr("populatonSize: Cannot find field; did you mean 'populationSize'?"));
  // The command line's flags: the same names and messages.
  SpecOverrides overrides;
  for (const char* name : {"neat", "HIERARCHICAL_NEAT", "Hierarchical-Neat", "ga", "STANDARD_GA"}) {
    overrides.algorithm = name;
    EXPECT_TRUE(CheckOverrides(overrides).ok()) << name;
  }
  overrides.algorithm = "gaa";
  EXPECT_THAT(CheckOverrides(overrides).message(),
              HasSubstr("--algorithm: unknown algorithm 'gaa' (choose neat, ga or random; did you "
                        "mean 'ga'?)"));
}

// The scanner finds enumeration values by their field's name: no name may mean two things.
TEST(SpecNamesTest, NoFieldNameIsAnEnumerationInOneMessageAndSomethingElseInAnother) {
  std::map<std::string, const pb::EnumDescriptor*> enums;
  for (const EnumField& f : EnumFields()) {
    for (const std::string& name : {f.path.back()->name(), f.path.back()->json_name()}) {
      const auto [it, added] = enums.emplace(name, f.path.back()->enum_type());
      EXPECT_EQ(it->second, f.path.back()->enum_type()) << name;
    }
  }
  std::vector<const pb::Descriptor*> queue{v1::ProjectSpec::descriptor()};
  for (std::size_t next = 0; next < queue.size(); ++next) {
    for (int i = 0; i < queue[next]->field_count(); ++i) {
      const pb::FieldDescriptor& field = *queue[next]->field(i);
      if (!field.enum_type()) {
        EXPECT_EQ(enums.count(field.name()), 0u) << field.full_name();
        EXPECT_EQ(enums.count(field.json_name()), 0u) << field.full_name();
      }
      const pb::Descriptor* inner = field.message_type();
      if (inner && std::find(queue.begin(), queue.end(), inner) == queue.end())
        queue.push_back(inner);
    }
  }
  // Numbers and JSON's null are the parser's, in a list too.
  StatusOr<v1::ProjectSpec> numbers =
      ParseSpec("network_generation { functions: [1, osc-saw] } algorithm: 2");
  ASSERT_TRUE(numbers.ok()) << numbers.status().message();
  EXPECT_EQ(numbers->algorithm(), v1::ProjectSpec::STANDARD_GA);
  EXPECT_EQ(numbers->network_generation().functions_size(), 2);
  numbers = ParseSpec(R"({"algorithm": null, "initialPopulation": "random"})");
  ASSERT_TRUE(numbers.ok()) << numbers.status().message();
  EXPECT_EQ(numbers->initial_population(), v1::ProjectSpec::RANDOM);
  // Comments and strings are left alone.
  const StatusOr<v1::ProjectSpec> spec =
      ParseSpec("name: \"algorithm: bogus\"  # algorithm: bogus\nalgorithm: ga");
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_EQ(spec->name(), "algorithm: bogus");
  EXPECT_EQ(spec->algorithm(), v1::ProjectSpec::STANDARD_GA);
}

}  // namespace
}  // namespace ero
