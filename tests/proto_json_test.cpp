// Issue 14: --json a script can rely on: every field present even at zero, 64-bit integers as
// numbers, enumerations by name, a message not set as null; and it reads back.
#include "common/io/proto_json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ero/v1/service.pb.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(ProtoJsonTest, ScriptJsonHasEveryFieldWithNumbersAsNumbers) {
  v1::ProjectStatus s;
  s.set_id(123456789012);
  s.set_name("a \"quoted\" name");
  s.set_state(v1::PROJECT_PAUSED);
  s.set_tasks_finished(0);
  const std::string json = ToScriptJson(s);
  EXPECT_THAT(json, HasSubstr("\"id\": 123456789012,"));           // a number, not "1234..."
  EXPECT_THAT(json, HasSubstr("\"generation\": 0,"));               // present at zero
  EXPECT_THAT(json, HasSubstr("\"tasks_finished\": 0,"));
  EXPECT_THAT(json, HasSubstr("\"state\": \"PROJECT_PAUSED\""));
  EXPECT_THAT(json, HasSubstr("\"name\": \"a \\\"quoted\\\" name\""));
  EXPECT_THAT(json, HasSubstr("\"last\": null"));                    // not set
  EXPECT_THAT(json, HasSubstr("\"error\": \"\""));
  // Every field of the message is there.
  for (int i = 0; i < v1::ProjectStatus::descriptor()->field_count(); ++i) {
    EXPECT_THAT(json, HasSubstr("\"" + v1::ProjectStatus::descriptor()->field(i)->name() + "\": "));
  }
  // protobuf's own mapping writes 64-bit integers as strings and leaves zeros out.
  EXPECT_THAT(ToJson(s, true), HasSubstr("\"id\": \"123456789012\""));
  EXPECT_THAT(ToJson(s, true), Not(HasSubstr("\"generation\"")));
  // It reads back into the same message.
  v1::ProjectStatus back;
  ASSERT_TRUE(ParseJson(json, &back).ok());
  EXPECT_EQ(back.SerializeAsString(), s.SerializeAsString());
  // One line for JSON lines.
  const std::string line = ToScriptJson(s, /*pretty=*/false);
  EXPECT_EQ(std::count(line.begin(), line.end(), '\n'), 1);
  EXPECT_THAT(line, HasSubstr("\"id\": 123456789012, \"name\""));
}

}  // namespace
}  // namespace ero
