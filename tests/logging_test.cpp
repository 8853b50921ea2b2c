// Issue 15 (part): the binaries' logs at a level, as text or as one JSON object per line for a
// cluster's log collector, every line parseable, messages escaped.
#include <gmock/gmock.h>
#include <google/protobuf/struct.pb.h>
#include <gtest/gtest.h>

#include "common/io/proto_json.h"
#include "tests/process_helpers.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

// The log's lines, each parsed; ERO's lines only (gRPC writes its own, as text).
std::vector<google::protobuf::Struct> JsonLines(const std::string& log) {
  std::vector<google::protobuf::Struct> lines;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("{", 0) != 0) continue;
    google::protobuf::Struct object;
    const Status parsed = ParseJson(line, &object);
    EXPECT_TRUE(parsed.ok()) << line << ": " << parsed.message();
    lines.push_back(object);
  }
  return lines;
}

TEST(LoggingTest, JsonLogsAreOneObjectPerLineWithTheMessageEscaped) {
  const fs::path dir = proc::Scratch("json_logs");
  const fs::path data = dir / "a \"quoted\" data dir";
  {
    proc::Process server({ERO_SERVER_BIN, "--listen", "127.0.0.1:0", "--data-dir", data.string(),
                          "--log-format", "json"},
                         dir / "server.log");
    ASSERT_TRUE(proc::WaitUntil(30.0, [&] {
      return proc::Read(dir / "server.log").find("listening on") != std::string::npos;
    }));
    server.Signal(SIGTERM);
    EXPECT_EQ(server.Wait(), 0);
  }
  const std::vector<google::protobuf::Struct> lines = JsonLines(proc::Read(dir / "server.log"));
  ASSERT_GE(lines.size(), 3u) << proc::Read(dir / "server.log");
  for (const google::protobuf::Struct& line : lines) {
    for (const char* key : {"time", "level", "logger", "message"}) {
      EXPECT_TRUE(line.fields().count(key)) << key;
    }
    EXPECT_EQ(line.fields().at("logger").string_value(), "ero-server");
    EXPECT_EQ(line.fields().at("level").string_value(), "info");
    EXPECT_THAT(line.fields().at("time").string_value(), ::testing::EndsWith("Z"));
  }
  // The data dir's quotes came through the escaping intact.
  EXPECT_THAT(lines[0].fields().at("message").string_value(),
              HasSubstr("data in " + data.string()));
  EXPECT_EQ(lines.back().fields().at("message").string_value(), "ero-server stopped");
}

TEST(LoggingTest, TheLevelHidesWhatIsLessSevereAndWrongValuesAreUsageErrors) {
  const fs::path dir = proc::Scratch("log_levels");
  {
    // A worker with no server retries, warning each time; at error level it says nothing.
    proc::Process quiet({ERO_WORKER_BIN, "--server", "127.0.0.1:1", "--log-level", "error"},
                        dir / "quiet.log");
    proc::Process json({ERO_WORKER_BIN, "--server", "127.0.0.1:1", "--log-format", "json"},
                       dir / "json.log");
    ASSERT_TRUE(proc::WaitUntil(30.0, [&] {
      return proc::Read(dir / "json.log").find("\"level\": \"warning\"") != std::string::npos;
    })) << proc::Read(dir / "json.log");
  }
  const std::string quiet = proc::Read(dir / "quiet.log");
  EXPECT_EQ(quiet.find("[warning]"), std::string::npos) << quiet;
  EXPECT_EQ(quiet.find("[info]"), std::string::npos) << quiet;
  for (const google::protobuf::Struct& line : JsonLines(proc::Read(dir / "json.log"))) {
    EXPECT_EQ(line.fields().at("logger").string_value(), "ero-worker");
  }
  const proc::Output format =
      proc::RunToEnd({ERO_SERVER_BIN, "--log-format", "xml"}, dir / "f.log");
  EXPECT_EQ(format.code, 1);
  EXPECT_THAT(format.text, HasSubstr("--log-format: unknown format 'xml' (choose text or json)"));
  const proc::Output level = proc::RunToEnd({ERO_WORKER_BIN, "--log-level", "loud"}, dir / "l.log");
  EXPECT_EQ(level.code, 1);
  EXPECT_THAT(level.text, HasSubstr("--log-level: unknown level 'loud' (choose trace, debug"));
}

}  // namespace
}  // namespace ero
