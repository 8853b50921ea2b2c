// Issue 14: one table of exit codes for `ero`, `ero-server` and `ero-worker` (README, "Exit
// codes"; common/cli/exit_codes.h), and every binary held to it: each code that a command line
// can provoke, provoked. 8 (a run stopped on an error) is RunCommandTest's, 130 (interrupted)
// ResumeTest's: they need a file changed under a run and a signal.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <regex>
#include <set>

#include "tests/process_helpers.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
using proc::Ero;
using proc::Output;
using proc::Process;
using proc::Read;
using proc::Scratch;
using proc::Server;
using proc::WriteSpec;

// The codes a table lists: its rows "| N | ...".
std::set<int> TableCodes(const std::string& text, const std::string& heading) {
  std::set<int> codes;
  const std::size_t start = text.find(heading);
  if (start == std::string::npos) return codes;
  const std::regex row(R"(^\| (\d+) \|)");
  std::istringstream in(text.substr(start));
  std::string line;
  bool table = false;
  while (std::getline(in, line)) {
    if (line.rfind("|", 0) == 0) {
      table = true;
      std::smatch m;
      if (std::regex_search(line, m, row)) codes.insert(std::stoi(m[1]));
    } else if (table) {
      break;  // the table's end
    }
  }
  return codes;
}

TEST(ExitCodeTest, TheReadmeTableListsEveryCodeOfTheHeader) {
  const std::string header = Read(fs::path(ERO_SOURCE_DIR) / "common/cli/exit_codes.h");
  std::set<int> declared;
  const std::regex constant(R"(inline constexpr int k\w+ = (\d+);)");
  for (std::sregex_iterator it(header.begin(), header.end(), constant), end; it != end; ++it) {
    declared.insert(std::stoi((*it)[1]));
  }
  ASSERT_GE(declared.size(), 10u);
  EXPECT_EQ(TableCodes(Read(fs::path(ERO_SOURCE_DIR) / "README.md"), "## Exit codes"), declared);
}

TEST(ExitCodeTest, EveryBinaryExitsWithTheDocumentedCode) {
  const fs::path dir = Scratch("exit_codes");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "x" population_size: 6 generations: 1
                                                   evaluation { seconds: 1 })");
  std::ofstream(dir / "broken.json") << "{\"nodes\": [";
  struct Case {
    std::vector<std::string> argv;
    int code;
    std::string says;
  };
  const std::string missing = (dir / "missing").string();
  std::vector<Case> cases = {
      // 1: usage, from every binary.
      {{ERO_BIN, "run", spec.string(), "--generation", "3"}, 1, "not expected"},
      {{ERO_BIN, "download", "1"}, 1, "--out is required"},
      {{ERO_BIN, "run", spec.string(), "--algorithm", "annealing"}, 1, "--algorithm"},
      {{ERO_SERVER_BIN, "--bogus"}, 1, "--bogus"},
      {{ERO_WORKER_BIN, "--bogus"}, 1, "--bogus"},
      // 2: a file given that cannot be used.
      {{ERO_BIN, "run", missing + ".txtpb"}, 2, "no such file"},
      {{ERO_BIN, "simulate", (dir / "broken.json").string()}, 2, "broken.json"},
      {{ERO_SERVER_BIN, "--data-dir", (dir / "data2").string(), "--client-token-file", missing},
       2,
       "token file"},
      {{ERO_WORKER_BIN, "--server", "127.0.0.1:1", "--token-file", missing}, 2, "token file"},
      // 3: no server there.
      {{ERO_BIN, "list", "--server", "127.0.0.1:1"}, 3, "cannot reach server"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Output o = proc::RunToEnd(cases[i].argv, dir / ("case_" + std::to_string(i) + ".log"));
    EXPECT_EQ(o.code, cases[i].code) << cases[i].argv[1] << ": " << o.text;
    EXPECT_THAT(o.text, HasSubstr(cases[i].says)) << cases[i].argv[1];
  }

  // Against a server with tokens.
  std::ofstream(dir / "client.token") << "client-secret\n";
  std::ofstream(dir / "worker.token") << "worker-secret\n";
  Server server(dir, "server",
                {"--client-token-file", (dir / "client.token").string(), "--worker-token-file",
                 (dir / "worker.token").string()});
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  const std::vector<std::string> token{"--server", s, "--token-file",
                                       (dir / "client.token").string()};
  auto with_token = [&](std::vector<std::string> args) {
    args.insert(args.end(), token.begin(), token.end());
    return Ero(dir, args);
  };
  // 3: refused for want of a token, client and worker alike.
  Output o = Ero(dir, {"list", "--server", s});
  EXPECT_EQ(o.code, 3) << o.text;
  EXPECT_THAT(o.text, HasSubstr("refused this client: this server needs a client token"));
  EXPECT_EQ(proc::Worker(dir, "tokenless", s)->Wait(), 3);
  // 4: no such project.
  o = with_token({"status", "7"});
  EXPECT_EQ(o.code, 4) << o.text;
  // 5: refused: a finished project paused.
  ASSERT_EQ(with_token({"submit", spec.string()}).code, 0);
  // (--json before any generation: every field there, numbers as numbers; ProtoJsonTest.)
  o = with_token({"status", "1", "--json"});
  EXPECT_THAT(o.text, HasSubstr("\"generation\": 0,"));
  EXPECT_THAT(o.text, HasSubstr("\"id\": 1,"));
  auto worker = proc::Worker(dir, "worker", s, {"--token-file", (dir / "worker.token").string()});
  ASSERT_EQ(with_token({"watch", "1"}).code, 0);
  o = with_token({"pause", "1"});
  EXPECT_EQ(o.code, 5) << o.text;
  EXPECT_THAT(o.text, HasSubstr("project 1 is finished"));
  // 6: a server error: its results folder gone under it.
  fs::remove_all(dir / "server-data" / "projects" / "1");
  o = with_token({"download", "1", "-o", (dir / "got").string()});
  EXPECT_EQ(o.code, 6) << o.text;
  // 9: a second server on the same data dir.
  o = proc::RunToEnd(
      {ERO_SERVER_BIN, "--listen", "127.0.0.1:0", "--data-dir", (dir / "server-data").string()},
      dir / "second.log");
  EXPECT_EQ(o.code, 9) << o.text;
  EXPECT_THAT(o.text, HasSubstr("in use by another process"));

  // 7: a recorded fitness that its replay does not give.
  ASSERT_EQ(Ero(dir, {"run", spec.string(), "--out", (dir / "run").string(), "--quiet"}).code, 0);
  const fs::path best = dir / "run" / "best" / "gen_0000.json";
  std::string record = Read(best);
  // A single box in 1 s moves nowhere: its fitness is 0, which JSON leaves out.
  ASSERT_EQ(record.find("\"fitness\""), std::string::npos) << record.substr(0, 300);
  record.insert(1, "\"fitness\": 3.5, ");
  std::ofstream(best) << record;
  o = Ero(dir, {"simulate", best.string(), "--project", (dir / "run").string()});
  EXPECT_EQ(o.code, 7) << o.text;
  EXPECT_THAT(o.text, HasSubstr("recorded     3.5 in generation 0: now 0"));
}

}  // namespace
}  // namespace ero
