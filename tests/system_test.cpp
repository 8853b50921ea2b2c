// The real binaries on loopback: ero-server, ero-worker processes and the ero client.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <thread>

#include <httplib.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/process_helpers.h"

namespace ero {
namespace {

using namespace ero::proc;  // NOLINT: the helpers are this file's vocabulary
using ::testing::HasSubstr;
using ::testing::Not;

const char* kSpec = R"(name: "system" population_size: 16 generations: 4
                       initial_population: RANDOM evaluation { seconds: 4 })";

// Submits, watches to the end, downloads; returns the folder.
fs::path RunOnServer(const fs::path& dir, const std::string& server, const fs::path& spec,
                     const std::string& name) {
  const Output submitted = Ero(dir, {"submit", spec.string(), "--server", server});
  EXPECT_EQ(submitted.code, 0) << submitted.text;
  const std::string id = submitted.text.substr(0, submitted.text.find('\n'));
  const Output watched = Ero(dir, {"--server", server, "watch", id});
  EXPECT_EQ(watched.code, 0) << watched.text;
  EXPECT_THAT(watched.text, HasSubstr("finished"));
  const fs::path out = dir / name;
  const Output downloaded = Ero(dir, {"download", id, "-o", out.string(), "--server", server});
  EXPECT_EQ(downloaded.code, 0) << downloaded.text;
  return out;
}

TEST(SystemTest, OneSpecGivesOneFolderThroughEroRunAndServersWithOneAndThreeWorkers) {
  const fs::path dir = Scratch("determinism");
  const fs::path spec = WriteSpec(dir, "spec", kSpec);
  const Output local = Ero(dir, {"run", spec.string(), "--out", (dir / "local").string(), "--quiet"});
  ASSERT_EQ(local.code, 0) << local.text;

  Server one(dir, "one");
  ASSERT_FALSE(one.address().empty()) << one.log();
  auto w = Worker(dir, "w", one.address());
  const fs::path by_one = RunOnServer(dir, one.address(), spec, "by_one");

  Server three(dir, "three");
  ASSERT_FALSE(three.address().empty()) << three.log();
  auto a = Worker(dir, "a", three.address());
  auto b = Worker(dir, "b", three.address());
  auto c = Worker(dir, "c", three.address());
  const fs::path by_three = RunOnServer(dir, three.address(), spec, "by_three");
  const Output workers = Ero(dir, {"workers", "--json", "--server", three.address()});
  for (const char* name : {"\"name\": \"a\"", "\"name\": \"b\"", "\"name\": \"c\""}) {
    EXPECT_THAT(workers.text, HasSubstr(name));
  }

  // An untrusted pool's server: every task evaluated by two workers that must agree.
  Server verifying(dir, "verifying", {"--verify-results"});
  ASSERT_FALSE(verifying.address().empty()) << verifying.log();
  auto v1 = Worker(dir, "v1", verifying.address());
  auto v2 = Worker(dir, "v2", verifying.address());
  const fs::path verified = RunOnServer(dir, verifying.address(), spec, "verified");

  const auto expected = Folder(dir / "local");
  EXPECT_EQ(expected.size(), 10u);  // spec, 3 CSV, 4 best, final population, robustness.csv
  EXPECT_EQ(Folder(by_one), expected);
  EXPECT_EQ(Folder(by_three), expected);
  EXPECT_EQ(Folder(verified), expected);
  EXPECT_THAT(verifying.log(), Not(HasSubstr("different results")));

  // Workers stop on SIGTERM; the server too.
  a->Signal(SIGTERM);
  EXPECT_EQ(a->Wait(), 0);
  three.process().Signal(SIGTERM);
  EXPECT_EQ(three.process().Wait(), 0);
  EXPECT_THAT(three.log(), HasSubstr("ero-server stopped"));
}

TEST(SystemTest, TwoProjectsAtOnceOnePausedAndResumed) {
  const fs::path dir = Scratch("two");
  const std::string body = R"(population_size: 16 generations: 4 initial_population: RANDOM
                               evaluation { seconds: 4 })";
  const fs::path first = WriteSpec(dir, "first", body + " name: \"first\" seed: 11");
  const fs::path second = WriteSpec(dir, "second", body + " name: \"second\" seed: 12");
  Server server(dir, "server");
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  // Both submitted before any worker comes; the first paused at once.
  ASSERT_EQ(Ero(dir, {"submit", first.string(), "--server", s}).text, "1\n");
  ASSERT_EQ(Ero(dir, {"submit", second.string(), "--server", s}).text, "2\n");
  const Output paused = Ero(dir, {"pause", "1", "--server", s});
  ASSERT_EQ(paused.code, 0) << paused.text;
  EXPECT_THAT(paused.text, HasSubstr("project 1: paused"));
  auto w1 = Worker(dir, "w1", s);
  auto w2 = Worker(dir, "w2", s);
  const Output second_done = Ero(dir, {"watch", "2", "--server", s});
  EXPECT_EQ(second_done.code, 0) << second_done.text;
  // The first has not moved.
  const Output status = Ero(dir, {"status", "1", "--json", "--server", s});
  EXPECT_THAT(status.text, HasSubstr("\"state\": \"PROJECT_PAUSED\""));
  EXPECT_THAT(status.text, HasSubstr("\"tasks_queued\": 16"));
  const Output listed = Ero(dir, {"list", "--server", s});
  EXPECT_THAT(listed.text, HasSubstr("paused"));
  EXPECT_THAT(listed.text, HasSubstr("finished"));
  ASSERT_EQ(Ero(dir, {"resume", "1", "--server", s}).code, 0);
  const Output first_done = Ero(dir, {"watch", "1", "--server", s});
  EXPECT_EQ(first_done.code, 0) << first_done.text;
  // Both downloaded, each what `ero run` makes of its spec.
  for (const auto& [id, spec] : {std::pair{"1", first}, std::pair{"2", second}}) {
    const fs::path got = dir / ("got_" + std::string(id));
    ASSERT_EQ(Ero(dir, {"download", id, "-o", got.string(), "--server", s}).code, 0);
    const fs::path local = dir / ("local_" + std::string(id));
    ASSERT_EQ(Ero(dir, {"run", spec.string(), "--out", local.string(), "--quiet"}).code, 0);
    EXPECT_EQ(Folder(got), Folder(local)) << id;
  }
  // The efficiency data: tasks in flight over time.
  const Output stats = Ero(dir, {"stats", "2", "--server", s});
  EXPECT_EQ(stats.code, 0);
  EXPECT_THAT(stats.text, HasSubstr("seconds,in_flight,queued"));
}

// An experiment on a cluster (docs/distributed.md, "An experiment on a server"): each seed
// submitted, the finished projects downloaded into OUT/NAME/seed_S, and `ero experiment` reads
// them back, runs none, and writes the summary an experiment on this machine writes.
TEST(SystemTest, SeedsRunOnAServerAreSummarisedByEroExperiment) {
  const fs::path dir = Scratch("experiment_on_server");
  const fs::path spec = WriteSpec(dir, "spec", kSpec);
  Server server(dir, "server");
  ASSERT_FALSE(server.address().empty()) << server.log();
  auto w = Worker(dir, "w", server.address());
  for (const char* seed : {"1", "2"}) {
    const Output submitted =
        Ero(dir, {"submit", spec.string(), "--seed", seed, "--server", server.address()});
    ASSERT_EQ(submitted.text, std::string(seed) + "\n") << submitted.text;
  }
  for (const char* id : {"1", "2"}) {
    ASSERT_EQ(Ero(dir, {"--server", server.address(), "watch", id}).code, 0);
    const fs::path into = dir / "cluster" / "system" / ("seed_" + std::string(id));
    ASSERT_EQ(Ero(dir, {"download", id, "-o", into.string(), "--server", server.address()}).code, 0);
  }
  const Output summed = Ero(dir, {"experiment", spec.string(), "--seeds", "2", "--out",
                                  (dir / "cluster").string()});
  ASSERT_EQ(summed.code, 0) << summed.text;
  EXPECT_THAT(summed.text, HasSubstr("system seed 1: finished in"));
  EXPECT_THAT(summed.text, HasSubstr("system seed 2: finished in"));
  const Output local = Ero(dir, {"experiment", spec.string(), "--seeds", "2", "--out",
                                 (dir / "local").string()});
  ASSERT_EQ(local.code, 0) << local.text;
  EXPECT_EQ(Folder(dir / "cluster"), Folder(dir / "local"));
}

TEST(SystemTest, ClientErrorsSayWhatToDo) {
  const fs::path dir = Scratch("errors");
  Server server(dir, "server");
  ASSERT_FALSE(server.address().empty()) << server.log();
  Output o = Ero(dir, {"status", "7", "--server", server.address()});
  EXPECT_EQ(o.code, 4);
  EXPECT_THAT(o.text, HasSubstr("error: no project 7"));
  // The address from the environment.
  o = Ero(dir, {"list"}, {"ERO_SERVER=" + server.address()});
  EXPECT_EQ(o.code, 0) << o.text;
  EXPECT_THAT(o.text, HasSubstr("state"));
  // A folder where a spec file is wanted, a file where a folder is (issue 12's wrong words).
  o = Ero(dir, {"submit", dir.string(), "--server", server.address()});
  EXPECT_NE(o.code, 0);
  EXPECT_THAT(o.text, HasSubstr(dir.string() + ": a folder, not a file"));
  o = Ero(dir, {"download", "1", "-o", (dir / "server.log").string(), "--server", server.address()});
  EXPECT_EQ(o.code, 2);
  EXPECT_THAT(o.text, HasSubstr("server.log: a file, not a folder"));
  o = Ero(dir, {"list", "--server", "127.0.0.1:1"});
  EXPECT_EQ(o.code, 3);
  EXPECT_THAT(o.text, HasSubstr("cannot reach server at 127.0.0.1:1"));
  const fs::path bad = WriteSpec(dir, "bad", "population_size: 1");
  o = Ero(dir, {"submit", bad.string(), "--server", server.address()});
  EXPECT_EQ(o.code, 2);
  EXPECT_THAT(o.text, HasSubstr("population_size: must be in [2, 100000], got 1"));
  const fs::path typo = WriteSpec(dir, "typo", "populaton_size: 10");
  o = Ero(dir, {"submit", typo.string(), "--server", server.address()});
  EXPECT_EQ(o.code, 2);
  EXPECT_THAT(o.text, HasSubstr("populaton_size"));
  // A finished project cannot be paused.
  const fs::path tiny = WriteSpec(dir, "tiny", "population_size: 4 generations: 1 evaluation { seconds: 1 }");
  auto w = Worker(dir, "w", server.address());
  ASSERT_EQ(Ero(dir, {"submit", tiny.string(), "--server", server.address()}).code, 0);
  ASSERT_EQ(Ero(dir, {"watch", "1", "--server", server.address()}).code, 0);
  o = Ero(dir, {"pause", "1", "--server", server.address()});
  EXPECT_EQ(o.code, 5);
  EXPECT_THAT(o.text, HasSubstr("project 1 is finished"));
  // Downloading into a folder with files in it.
  const fs::path full = dir / "full";
  fs::create_directories(full);
  std::ofstream(full / "keep.txt") << "x";
  o = Ero(dir, {"download", "1", "-o", full.string(), "--server", server.address()});
  EXPECT_EQ(o.code, 2);
  EXPECT_THAT(o.text, HasSubstr("is not empty"));
  EXPECT_TRUE(fs::exists(full / "keep.txt"));
  // Not even with --overwrite: it replaces results folders only.
  o = Ero(dir, {"download", "1", "-o", full.string(), "--overwrite", "--server", server.address()});
  EXPECT_EQ(o.code, 2);
  EXPECT_THAT(o.text, HasSubstr("holds no run (no spec.txtpb)"));
  EXPECT_TRUE(fs::exists(full / "keep.txt"));
  // A results folder is replaced whole: a file the new download lacks does not stay (issue 12).
  const fs::path got = dir / "got";
  ASSERT_EQ(Ero(dir, {"download", "1", "-o", got.string(), "--server", server.address()}).code, 0);
  std::ofstream(got / "stale.csv") << "old";
  o = Ero(dir, {"download", "1", "-o", got.string() + "/", "--overwrite", "--server", server.address()});
  EXPECT_EQ(o.code, 0) << o.text;
  EXPECT_FALSE(fs::exists(got / "stale.csv"));
  EXPECT_TRUE(fs::exists(got / "spec.txtpb"));
  EXPECT_FALSE(fs::exists(dir / "got.download"));
  EXPECT_FALSE(fs::exists(dir / "got.replaced"));
  // Wrong flags.
  o = Ero(dir, {"status", "--server", server.address()});
  EXPECT_NE(o.code, 0);
  EXPECT_THAT(o.text, HasSubstr("id is required"));
}

TEST(SystemTest, AWorkerKilledMidRunLosesItsTasksToAnother) {
  const fs::path dir = Scratch("killed");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "killed" population_size: 16 generations: 4
                                   initial_population: RANDOM evaluation { seconds: 30 })");
  // No backup copies: the survivor must get the task through the lease's expiry.
  Server server(dir, "server",
                {"--lease-seconds", "2", "--heartbeat-seconds", "0.5", "--no-backups"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  ASSERT_EQ(Ero(dir, {"submit", spec.string(), "--server", s}).code, 0);
  // A worker frozen while it holds a task, then killed.
  auto doomed = Worker(dir, "doomed", s);
  const bool holding = WaitUntil(
      60.0,
      [&] {
        // (Any number in flight: exactly one, with batched leases, is a generation's tail only.)
        static const std::regex in_flight(R"( ([1-9][0-9]*) in flight)");
        doomed->Signal(SIGSTOP);
        const bool held =
            std::regex_search(Ero(dir, {"status", "1", "--server", s}).text, in_flight);
        if (!held) doomed->Signal(SIGCONT);
        return held;
      },
      std::chrono::milliseconds(20));
  ASSERT_TRUE(holding) << "the worker never held a task";
  doomed->Signal(SIGKILL);
  doomed->Wait();
  auto survivor = Worker(dir, "survivor", s);
  const Output watched = Ero(dir, {"watch", "1", "--server", s});
  EXPECT_EQ(watched.code, 0) << watched.text;
  EXPECT_THAT(server.log(), HasSubstr("leases expired"));
  const fs::path got = dir / "got";
  ASSERT_EQ(Ero(dir, {"download", "1", "-o", got.string(), "--server", s}).code, 0);
  ASSERT_EQ(Ero(dir, {"run", spec.string(), "--out", (dir / "local").string(), "--quiet"}).code, 0);
  EXPECT_EQ(Folder(got), Folder(dir / "local"));
}

// The dashboard as the gRPC side: an address reachable from other machines needs TLS or an
// explicit --plaintext; a bad one is named.
TEST(SystemTest, TheServersDashboardAddressIsChecked) {
  const fs::path dir = Scratch("dashboard_flags");
  auto server = [&](const std::vector<std::string>& extra) {
    std::vector<std::string> argv{ERO_SERVER_BIN, "--listen", "127.0.0.1:0", "--data-dir",
                                  (dir / "data").string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    Process p(argv, dir / "server.log");
    Output out;
    out.code = p.Wait();
    out.text = Read(dir / "server.log");
    return out;
  };
  Output o = server({"--http", "0.0.0.0:0"});
  EXPECT_EQ(o.code, 1);
  EXPECT_THAT(o.text, HasSubstr("--http 0.0.0.0:0 is reachable from other machines"));
  o = server({"--http", "127.0.0.1:http"});
  EXPECT_EQ(o.code, 1);
  EXPECT_THAT(o.text, HasSubstr("--http: '127.0.0.1:http' is not host:port"));
}

// The dashboard's replays come from ero-worker processes (a replay task), and a recorded best
// creature's replay ends where `ero simulate --project` says it ends.
TEST(SystemTest, TheDashboardsReplayIsRecordedByAWorkerAndEndsWhereSimulateSays) {
  const fs::path dir = Scratch("dashboard_replay");
  const fs::path spec = WriteSpec(dir, "spec", kSpec);
  Server server(dir, "server", {"--http", "127.0.0.1:0"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  std::smatch m;
  const std::string log = server.log();
  ASSERT_TRUE(std::regex_search(log, m, std::regex(R"(dashboard at http://127\.0\.0\.1:([0-9]+)/)")))
      << log;
  const int port = std::stoi(m[1]);
  auto worker = Worker(dir, "w", server.address());
  const fs::path got = RunOnServer(dir, server.address(), spec, "got");

  httplib::Client http("127.0.0.1", port);
  http.set_read_timeout(90, 0);
  const httplib::Result replay = http.Get("/api/projects/1/replay?generation=3");
  ASSERT_TRUE(replay);
  ASSERT_EQ(replay->status, 200) << replay->body;
  // The viewer's data: the last frame's centre of mass, from the packed floats.
  const std::regex packed(R"x("centre_of_mass":"([A-Za-z0-9+/=]*)")x");
  std::smatch c;
  ASSERT_TRUE(std::regex_search(replay->body, c, packed));
  const std::string bytes = Unbase64(c[1]);
  ASSERT_GE(bytes.size(), 12u);
  float last[3];
  std::memcpy(last, bytes.data() + bytes.size() - 12, 12);

  const Output simulated = Ero(dir, {"simulate", "--json", "--project", got.string(),
                                     (got / "best" / "gen_0003.json").string()});
  ASSERT_EQ(simulated.code, 0) << simulated.text;
  std::smatch f;
  ASSERT_TRUE(std::regex_search(
      simulated.text, f,
      std::regex(R"x("final_centre": ?\{"x": ?([-0-9.e]+), ?"y": ?([-0-9.e]+), ?"z": ?([-0-9.e]+)\})x")))
      << simulated.text;
  EXPECT_NEAR(last[0], std::stod(f[1]), 1e-4);
  EXPECT_NEAR(last[1], std::stod(f[2]), 1e-4);
  EXPECT_NEAR(last[2], std::stod(f[3]), 1e-4);
  EXPECT_THAT(replay->body, HasSubstr("\"title\":\"system, generation 3: the best"));
}

// Issue 12: a data dir serves one server, and a port one server (gRPC would share it, and
// calls would alternate between the two).
TEST(SystemTest, ASecondServerOnTheSameDataDirOrPortIsRefused) {
  const fs::path dir = Scratch("second_server");
  Server first(dir, "first");
  ASSERT_FALSE(first.address().empty()) << first.log();
  auto start = [&](const std::string& listen, const fs::path& data, const std::string& name) {
    return proc::RunToEnd({ERO_SERVER_BIN, "--listen", listen, "--data-dir", data.string()},
                          dir / (name + ".log"));
  };
  const Output same_dir = start("127.0.0.1:0", dir / "first-data", "same_dir");
  EXPECT_EQ(same_dir.code, 9) << same_dir.text;
  EXPECT_THAT(same_dir.text, HasSubstr("is in use by another process (pid "));
  const Output same_port = start(first.address(), dir / "other-data", "same_port");
  EXPECT_EQ(same_port.code, 9) << same_port.text;
  EXPECT_THAT(same_port.text, HasSubstr("cannot listen there (in use"));
  // The first goes on alone; once it is gone, the data dir is free again (even after kill -9).
  const Output listed = Ero(dir, {"list", "--server", first.address()});
  EXPECT_EQ(listed.code, 0) << listed.text;
  first.process().Signal(SIGKILL);
  first.process().Wait();
  Server again(dir, "again", {}, "127.0.0.1:0", dir / "first-data");
  EXPECT_FALSE(again.address().empty()) << again.log();
}

// List flags take one comma-separated value, so the specs after them stay specs (the
// documented `ero experiment --cross-environments water,sea-floor A.txtpb B.txtpb`).
TEST(SystemTest, ListFlagsBeforeTheSpecsLeaveTheSpecsAlone) {
  const fs::path dir = Scratch("list_flags");
  const fs::path a = WriteSpec(dir, "a", "name: \"a\" population_size: 4 generations: 1 evaluation { seconds: 0.5 }");
  const fs::path b = WriteSpec(dir, "b", "name: \"b\" population_size: 4 generations: 1 evaluation { seconds: 0.5 }");
  const Output o = Ero(dir, {"experiment", "--seeds", "1", "--cross-environments", "water,sea-floor",
                             "--algorithms", "neat,random", a.string(), b.string(), "--out",
                             (dir / "x").string()});
  ASSERT_EQ(o.code, 0) << o.text;
  const std::string summary = Read(dir / "x" / "summary.md");
  for (const char* config : {"a-neat", "a-random", "b-neat", "b-random"}) {
    EXPECT_THAT(summary, HasSubstr(config)) << summary;
  }
}

// Issue 14: every binary says its release, its commit and the protocol it speaks, and exits 0.
TEST(SystemTest, EveryBinaryPrintsItsVersion) {
  const fs::path dir = Scratch("version");
  const proc::Output git = proc::RunToEnd(
      {"/usr/bin/git", "-C", ERO_SOURCE_DIR, "rev-parse", "--short=12", "HEAD"}, dir / "git.log");
  std::string head = git.code == 0 ? git.text : "unknown";
  if (!head.empty() && head.back() == '\n') head.pop_back();
  for (const std::string binary : {ERO_BIN, ERO_SERVER_BIN, ERO_WORKER_BIN}) {
    const std::string name = fs::path(binary).filename().string();
    const fs::path log = dir / (name + ".log");
    Process p({binary, "--version"}, log);
    EXPECT_EQ(p.Wait(), 0) << name;
    const std::string text = Read(log);
    std::smatch match;
    ASSERT_TRUE(std::regex_match(
        text, match,
        std::regex(name + R"( [0-9]+\.[0-9]+\.[0-9]+ \(commit ([0-9a-f]{12}|unknown)(-modified)?, )"
                          R"(protocol [0-9]+\)\n)")))
        << text;
    // Issue 15: the commit is the source tree's (the build ran in this checkout).
    EXPECT_EQ(match[1].str(), head) << text;
  }
}

// Issue 14: a wrong or missing argument is a usage error, exit 1, for every binary (CLI11's own
// codes, 105-109, do not leak), and says what was wrong.
TEST(SystemTest, UsageErrorsExitWithOne) {
  const fs::path dir = Scratch("usage");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{ERO_BIN, "run", "x.txtpb", "--generation", "3"}, "--generation"},
      {{ERO_BIN, "download", "1"}, "-o"},
      {{ERO_BIN}, "subcommand"},
      {{ERO_BIN, "run"}, "spec"},
      {{ERO_SERVER_BIN, "--bogus"}, "--bogus"},
      {{ERO_WORKER_BIN, "--bogus"}, "--bogus"},
  };
  int n = 0;
  for (const auto& [argv, named] : cases) {
    const fs::path log = dir / ("case" + std::to_string(n++) + ".log");
    Process p(argv, log);
    EXPECT_EQ(p.Wait(), 1) << argv[0] << " " << (argv.size() > 1 ? argv[1] : "") << "\n" << Read(log);
    EXPECT_THAT(Read(log), HasSubstr(named));
  }
}

}  // namespace
}  // namespace ero
