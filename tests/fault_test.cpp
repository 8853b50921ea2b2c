// Fault injection with the real binaries on loopback (docs/reliability.md): a frozen worker, a
// server killed mid-generation, damaged state databases, a poison task that crashes its
// workers, tokens, and a thousand bad requests. Each asserts what happened.
#include <chrono>
#include <fstream>
#include <cstdlib>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/reflection.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include "common/rpc/task_codec.h"
#include "ero/v1/service.grpc.pb.h"
#include "tests/metrics_scrape.h"
#include "tests/process_helpers.h"

namespace ero {
namespace {

using namespace ero::proc;  // NOLINT: the helpers are this file's vocabulary
using ::testing::HasSubstr;
using ::testing::Not;

// The generation `ero status` reports, or -1.
int GenerationOf(const fs::path& dir, const std::string& server, const std::string& id) {
  const Output out = Ero(dir, {"status", id, "--server", server});
  std::smatch m;
  const std::regex generation(R"(generation\s+([0-9]+) of)");
  return std::regex_search(out.text, m, generation) ? std::stoi(m[1]) : -1;
}

// Waits (at most a minute) until the project reaches `generation`; returns whether it did.
bool WaitForGeneration(const fs::path& dir, const std::string& server, const std::string& id,
                       int generation) {
  return WaitUntil(60.0, [&] { return GenerationOf(dir, server, id) >= generation; });
}

// Freezes `worker` (SIGSTOP) at a moment it holds a task of project `id`, within a minute;
// returns whether it caught one. Between tries it runs for 20 ms.
bool FreezeHoldingATask(Process& worker, const fs::path& dir, const std::string& server,
                        const std::string& id) {
  return WaitUntil(
      60.0,
      [&] {
        // (The worker holds its threads' tasks and some ready: any number in flight will do.
        // Exactly one, as this asked before workers leased in batches, is a generation's tail
        // only, which a probe can miss in every generation of a short run.)
        static const std::regex in_flight(R"( ([1-9][0-9]*) in flight)");
        worker.Signal(SIGSTOP);
        const bool holding =
            std::regex_search(Ero(dir, {"status", id, "--server", server}).text, in_flight);
        if (!holding) worker.Signal(SIGCONT);
        return holding;
      },
      std::chrono::milliseconds(20));
}

std::string Submit(const fs::path& dir, const std::string& server, const fs::path& spec) {
  const Output out = Ero(dir, {"submit", spec.string(), "--server", server});
  EXPECT_EQ(out.code, 0) << out.text;
  return out.text.substr(0, out.text.find('\n'));
}

fs::path Download(const fs::path& dir, const std::string& server, const std::string& id,
                  const std::string& name) {
  const fs::path out = dir / name;
  const Output got = Ero(dir, {"download", id, "-o", out.string(), "--server", server});
  EXPECT_EQ(got.code, 0) << got.text;
  return out;
}

fs::path LocalRun(const fs::path& dir, const fs::path& spec) {
  const fs::path out = dir / "undisturbed";
  const Output run = Ero(dir, {"run", spec.string(), "--out", out.string(), "--quiet"});
  EXPECT_EQ(run.code, 0) << run.text;
  return out;
}

// 2. A frozen worker: its leases run out, the run completes without it, and its results are
// ignored when it wakes up.
TEST(FaultTest, AStoppedWorkersLeasesExpireAndItsLateResultsAreIgnored) {
  const fs::path dir = Scratch("sigstop");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "sigstop" population_size: 16
      generations: 3 initial_population: RANDOM evaluation { seconds: 30 })");
  Server server(dir, "server", {"--lease-seconds", "2", "--heartbeat-seconds", "0.5", "--no-backups"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  const std::string id = Submit(dir, s, spec);
  auto frozen = Worker(dir, "frozen", s);
  ASSERT_TRUE(FreezeHoldingATask(*frozen, dir, s, id)) << "the worker never held a task";
  auto other = Worker(dir, "other", s);
  const Output watched = Ero(dir, {"watch", id, "--server", s});
  EXPECT_EQ(watched.code, 0) << watched.text;
  EXPECT_THAT(server.log(), HasSubstr("leases expired"));
  // Awake again, it finishes the task it held: the server takes it back or ignores it.
  frozen->Signal(SIGCONT);
  const bool dropped = WaitUntil(30.0, [&] {
    const std::string log = Read(dir / "frozen.log");
    return log.find("taken back by the server") != std::string::npos ||
           log.find("ignored by the server") != std::string::npos;
  });
  EXPECT_TRUE(dropped) << Read(dir / "frozen.log");
  EXPECT_EQ(Folder(Download(dir, s, id, "got")), Folder(LocalRun(dir, spec)));
}

// 3. The server killed with -9 mid-generation, twice, and restarted on the same data dir: the
// run completes with the results of an undisturbed run, byte for byte.
TEST(FaultTest, AServerKilledTwiceMidRunFinishesWithTheUndisturbedResults) {
  const fs::path dir = Scratch("server_killed");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "restarts" population_size: 40
      generations: 12 initial_population: RANDOM evaluation { seconds: 20 })");
  const fs::path data = dir / "data";
  auto first = std::make_unique<Server>(dir, "server1", std::vector<std::string>{},
                                        "127.0.0.1:0", data);
  ASSERT_FALSE(first->address().empty()) << first->log();
  const std::string s = first->address();
  const std::string id = Submit(dir, s, spec);
  auto worker = Worker(dir, "worker", s);
  // A watcher from the start: it waits out both restarts (issue 11) and ends with the run.
  Process watcher({ERO_BIN, "watch", id, "--server", s}, dir / "watch.log");
  ASSERT_TRUE(WaitForGeneration(dir, s, id, 3));
  first->process().Signal(SIGKILL);
  first->process().Wait();
  auto second = std::make_unique<Server>(dir, "server2", std::vector<std::string>{}, s, data);
  ASSERT_EQ(second->address(), s) << second->log();
  EXPECT_THAT(second->log(), HasSubstr("resumed at generation"));
  ASSERT_TRUE(WaitForGeneration(dir, s, id, 7));
  second->process().Signal(SIGKILL);
  second->process().Wait();
  Server third(dir, "server3", {}, s, data);
  ASSERT_EQ(third.address(), s) << third.log();
  const Output watched = Ero(dir, {"watch", id, "--server", s});
  EXPECT_EQ(watched.code, 0) << watched.text << third.log();
  EXPECT_EQ(watcher.Wait(), 0) << Read(dir / "watch.log");
  const std::string watch_log = Read(dir / "watch.log");
  EXPECT_THAT(watch_log, HasSubstr("unavailable: reconnecting"));
  EXPECT_THAT(watch_log, HasSubstr("reconnected"));
  EXPECT_THAT(watch_log, HasSubstr("gen   11"));
  EXPECT_THAT(watch_log, HasSubstr("finished"));
  std::istringstream lines(watch_log);
  for (std::string l; std::getline(lines, l);) EXPECT_LE(l.size(), 80u) << l;
  EXPECT_EQ(Folder(Download(dir, s, id, "got")), Folder(LocalRun(dir, spec)));
  EXPECT_THAT(Read(dir / "worker.log"), HasSubstr("registering again"));
}

// Graceful stop: SIGTERM mid-generation keeps the results the generation had; the next start
// takes them back and the run still ends as an undisturbed one.
TEST(FaultTest, AServerStoppedWithSigtermKeepsTheGenerationInProgress) {
  const fs::path dir = Scratch("sigterm");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "sigterm" population_size: 60
      generations: 6 initial_population: RANDOM evaluation { seconds: 20 })");
  const fs::path data = dir / "data";
  auto first = std::make_unique<Server>(dir, "server1", std::vector<std::string>{},
                                        "127.0.0.1:0", data);
  ASSERT_FALSE(first->address().empty()) << first->log();
  const std::string s = first->address();
  const std::string id = Submit(dir, s, spec);
  auto worker = Worker(dir, "worker", s);
  ASSERT_TRUE(WaitForGeneration(dir, s, id, 2));
  // Stopped when the generation in progress has some results and many tasks to go.
  const bool midway = WaitUntil(
      120.0,
      [&] {
        const std::string text = Ero(dir, {"status", id, "--server", s}).text;
        std::smatch m;
        if (!std::regex_search(text, m, std::regex(R"(([0-9]+) in flight, ([0-9]+) queued)"))) {
          return false;
        }
        const int open = std::stoi(m[1]) + std::stoi(m[2]);
        return std::stoi(m[2]) >= 15 && open <= 55;  // of 60
      },
      std::chrono::milliseconds(0));
  ASSERT_TRUE(midway);
  first->process().Signal(SIGTERM);
  EXPECT_EQ(first->process().Wait(), 0);
  Server second(dir, "server2", {}, s, data);
  ASSERT_EQ(second.address(), s) << second.log();
  std::smatch m;
  const std::string log = second.log();
  ASSERT_TRUE(std::regex_search(log, m, std::regex(R"(resumed at generation [0-9]+, ([0-9]+) of its results kept)")))
      << log;
  EXPECT_GT(std::stoi(m[1]), 0) << log;
  EXPECT_EQ(Ero(dir, {"watch", id, "--server", s}).code, 0);
  EXPECT_EQ(Folder(Download(dir, s, id, "got")), Folder(LocalRun(dir, spec)));
}

// A worker stopped while its evaluation runs longer than its grace gives the task back: queued
// again at once (no lease runs out), evaluated by another worker, and the run completes.
TEST(FaultTest, AStoppingWorkerGivesBackTheTasksItCannotFinish) {
  const fs::path dir = Scratch("give_back");
  // Single boxes (never invalid, never stopped) for an hour at 1 000 steps a second: seconds
  // of work per task.
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "long" population_size: 2 generations: 1
      initial_population: MINIMAL
      evaluation { seconds: 3600 physics { steps_per_second: 1000 } check { substeps: 0 } })");
  Server server(dir, "server", {"--lease-seconds", "600", "--no-backups"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  const std::string id = Submit(dir, s, spec);
  auto stopping = Worker(dir, "stopping", s, {"--stop-grace", "0.2"});
  ASSERT_TRUE(WaitUntil(
      60.0,
      [&] {
        return Ero(dir, {"status", id, "--server", s}).text.find(" 1 in flight") !=
               std::string::npos;
      },
      std::chrono::milliseconds(20)));
  stopping->Signal(SIGTERM);
  EXPECT_EQ(stopping->Wait(), 0);
  const std::string log = Read(dir / "stopping.log");
  if (log.find("giving them back") != std::string::npos) {
    EXPECT_THAT(log, HasSubstr("gave 1 tasks back"));
    EXPECT_THAT(server.log(), HasSubstr("gave back 1 tasks"));
  } else {
    // The evaluation ended within the grace after all: sent, not given back.
    ADD_FAILURE() << "the task finished within 0.2 s; make the evaluations longer\n" << log;
  }
  auto other = Worker(dir, "other", s);
  EXPECT_EQ(Ero(dir, {"watch", id, "--server", s}).code, 0);
  EXPECT_THAT(server.log(), Not(HasSubstr("leases expired")));
}

void Sql(const fs::path& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
}

// 4. Damaged state between two runs of the server: a project whose newest checkpoint was
// altered goes on from the one before (and still ends as an undisturbed run); one whose
// database was truncated is reported and listed as failed, its files kept; nothing else lost.
TEST(FaultTest, DamagedStateIsReportedAndTheGoodCheckpointsAreUsed) {
  const fs::path dir = Scratch("damaged");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "damaged" population_size: 30
      generations: 40 initial_population: RANDOM evaluation { seconds: 10 })");
  const fs::path data = dir / "data";
  std::string s;
  {
    Server server(dir, "server1", {}, "127.0.0.1:0", data);
    ASSERT_FALSE(server.address().empty()) << server.log();
    s = server.address();
    const std::string a = Submit(dir, s, spec);
    const std::string b = Submit(dir, s, spec);
    auto worker = Worker(dir, "worker1", s);
    ASSERT_TRUE(WaitForGeneration(dir, s, a, 3));
    ASSERT_TRUE(WaitForGeneration(dir, s, b, 3));
    EXPECT_EQ(Ero(dir, {"pause", a, "--server", s}).code, 0);
    EXPECT_EQ(Ero(dir, {"pause", b, "--server", s}).code, 0);
    worker->Signal(SIGTERM);
    EXPECT_EQ(worker->Wait(), 0);
    server.process().Signal(SIGTERM);
    EXPECT_EQ(server.process().Wait(), 0);
  }
  // Project 1: the newest checkpoint's bytes altered, its digest not. Project 2: cut short.
  Sql(data / "state" / "1.db",
      "UPDATE checkpoints SET data = CAST(X'00' AS BLOB) || substr(data, 2) WHERE generation = "
      "(SELECT MAX(generation) FROM checkpoints)");
  fs::resize_file(data / "state" / "2.db", 1000);

  Server server(dir, "server2", {}, s, data);
  ASSERT_EQ(server.address(), s) << server.log();
  const std::string log = server.log();
  EXPECT_THAT(log, HasSubstr("project 1: checkpoint of generation"));
  EXPECT_THAT(log, HasSubstr("do not match their digest (skipped)"));
  EXPECT_THAT(log, HasSubstr("project 2: state database damaged"));
  const Output two = Ero(dir, {"status", "2", "--server", s});
  EXPECT_THAT(two.text, HasSubstr("failed"));
  EXPECT_THAT(two.text, HasSubstr("damaged"));
  EXPECT_TRUE(fs::exists(data / "projects" / "2" / "generations.csv"));
  EXPECT_TRUE(fs::exists(data / "state" / "2.db"));  // kept for whoever wants to look
  // Project 1 was paused and stays paused; resumed, it ends as if nothing had happened.
  EXPECT_THAT(Ero(dir, {"status", "1", "--server", s}).text, HasSubstr("paused"));
  auto worker = Worker(dir, "worker2", s);
  EXPECT_EQ(Ero(dir, {"resume", "1", "--server", s}).code, 0);
  EXPECT_EQ(Ero(dir, {"watch", "1", "--server", s}).code, 0);
  EXPECT_EQ(Folder(Download(dir, s, "1", "got")), Folder(LocalRun(dir, spec)));
  // The broken project can still be removed, which deletes its files.
  EXPECT_EQ(Ero(dir, {"remove", "2", "--server", s}).code, 0);
  EXPECT_FALSE(fs::exists(data / "projects" / "2"));
}

// 4b. A results file shorter than the newest checkpoint recorded (a machine that crashed before
// its disk caught up): the server goes on from an older checkpoint that fits.
TEST(FaultTest, AResultsFileShorterThanTheNewestCheckpointFallsBackToAnOlderOne) {
  const fs::path dir = Scratch("short_file");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "short" population_size: 30
      generations: 30 initial_population: RANDOM evaluation { seconds: 10 })");
  const fs::path data = dir / "data";
  std::string s;
  {
    Server server(dir, "server1", {}, "127.0.0.1:0", data);
    ASSERT_FALSE(server.address().empty()) << server.log();
    s = server.address();
    const std::string id = Submit(dir, s, spec);
    auto worker = Worker(dir, "worker1", s);
    ASSERT_TRUE(WaitForGeneration(dir, s, id, 4));
    EXPECT_EQ(Ero(dir, {"pause", id, "--server", s}).code, 0);
    worker->Signal(SIGTERM);
    EXPECT_EQ(worker->Wait(), 0);
    server.process().Signal(SIGTERM);
    EXPECT_EQ(server.process().Wait(), 0);
  }
  const fs::path csv = data / "projects" / "1" / "generations.csv";
  fs::resize_file(csv, fs::file_size(csv) - 1);
  Server server(dir, "server2", {}, s, data);
  ASSERT_EQ(server.address(), s) << server.log();
  EXPECT_THAT(server.log(), HasSubstr("the checkpoint recorded"));
  EXPECT_THAT(server.log(), HasSubstr("(skipped)"));
  auto worker = Worker(dir, "worker2", s);
  EXPECT_EQ(Ero(dir, {"resume", "1", "--server", s}).code, 0);
  EXPECT_EQ(Ero(dir, {"watch", "1", "--server", s}).code, 0);
  EXPECT_EQ(Folder(Download(dir, s, "1", "got")), Folder(LocalRun(dir, spec)));
}

// 5. A poison task that crashes every worker that evaluates it: failed after three attempts,
// with its reason, and the run completes.
TEST(FaultTest, APoisonTaskThatCrashesItsWorkersIsFailedAfterThreeAttempts) {
  const fs::path dir = Scratch("poison");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "poison" population_size: 8
      generations: 3 initial_population: RANDOM evaluation { seconds: 4 })");
  Server server(dir, "server",
                {"--lease-seconds", "3", "--heartbeat-seconds", "0.5", "--max-attempts", "3",
                 "--no-backups", "--metrics", "127.0.0.1:0"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  const std::string id = Submit(dir, s, spec);
  // A supervisor: a crashed worker is started again, as systemd would.
  int crashes = 0;
  std::unique_ptr<Process> worker;
  WaitUntil(120.0, [&] {
    if (!worker || worker->Exited()) {
      if (worker) ++crashes;
      worker = Worker(dir, "worker" + std::to_string(crashes), s, {},
                      {"ERO_FAULT_CRASH_TASK=1:3"});
    }
    return Ero(dir, {"status", id, "--server", s}).text.find("finished") != std::string::npos;
  });
  const Output final = Ero(dir, {"status", id, "--server", s});
  EXPECT_THAT(final.text, HasSubstr("finished"));
  // Giving up is said: in `ero status` and in the server's log.
  EXPECT_THAT(final.text, HasSubstr("given up    1 tasks"));
  EXPECT_THAT(server.log(), HasSubstr("1 tasks given up: every attempt was lost"));
  // Three charged attempts. A worker holds its next tasks ready beside the one it runs, so the
  // first crash may lose the poison task in company: then nobody is charged, and the poison
  // task, evaluated alone from then on, costs three more crashes. Or the worker died with the
  // result before it unsent, so that the server took the poison task for one waiting behind it,
  // and the next worker took it over (a hand-over, docs/reliability.md row 5): the dead one is
  // not charged either.
  EXPECT_GE(crashes, 3);
  EXPECT_LE(crashes, 4);
  if (crashes == 4 && server.log().find("lost together by workers") == std::string::npos) {
    EXPECT_GE(Scrape(MetricsUrl(server))["ero_tasks_handed_over_total"], 1);
  }
  // The tasks held with it were not given up with it (below: one failed individual).
  EXPECT_THAT(Read(dir / "worker0.log"), HasSubstr("ERO_FAULT_CRASH_TASK"));
  // Generation 1's fourth individual is recorded as failed, and nobody else.
  const std::string csv = Read(Download(dir, s, id, "got") / "individuals.csv");
  std::vector<std::string> failed;
  std::istringstream lines(csv);
  int row_in_generation_1 = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("1,", 0) == 0) {
      if (row_in_generation_1++ == 3) {
        EXPECT_THAT(line, HasSubstr(",failed,")) << line;
      }
    }
    if (line.find(",failed,") != std::string::npos) failed.push_back(line);
  }
  EXPECT_EQ(failed.size(), 1u) << csv;
}

// 6. Tokens: none, a wrong one, the worker's on a client call; a worker without one.
TEST(FaultTest, CallsWithoutTheRightTokenAreRefusedAndTokensNeverLogged) {
  const fs::path dir = Scratch("tokens");
  std::ofstream(dir / "client.token") << "client-secret-4f1c\n";
  std::ofstream(dir / "worker.token") << "worker-secret-9b2e\n";
  std::ofstream(dir / "wrong.token") << "guess\n";
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "tokens" population_size: 6
      generations: 2 evaluation { seconds: 2 })");
  Server server(dir, "server",
                {"--client-token-file", (dir / "client.token").string(), "--worker-token-file",
                 (dir / "worker.token").string()});
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  const Output none = Ero(dir, {"submit", spec.string(), "--server", s});
  EXPECT_EQ(none.code, 3);
  EXPECT_THAT(none.text, HasSubstr("needs a client token"));
  const Output wrong = Ero(dir, {"list", "--server", s, "--token-file", (dir / "wrong.token").string()});
  EXPECT_EQ(wrong.code, 3);
  EXPECT_THAT(wrong.text, HasSubstr("wrong token"));
  const Output swapped = Ero(dir, {"list", "--server", s, "--token-file", (dir / "worker.token").string()});
  EXPECT_EQ(swapped.code, 3);
  EXPECT_THAT(swapped.text, HasSubstr("a worker token cannot call client operations"));
  // A worker without a token, or with the client's, is refused and exits.
  auto tokenless = Worker(dir, "tokenless", s);
  EXPECT_EQ(tokenless->Wait(), 3);
  EXPECT_THAT(Read(dir / "tokenless.log"), HasSubstr("needs a worker token"));
  auto clientish = Worker(dir, "clientish", s, {"--token-file", (dir / "client.token").string()});
  EXPECT_EQ(clientish->Wait(), 3);
  EXPECT_THAT(Read(dir / "clientish.log"), HasSubstr("a client token cannot call worker operations"));
  // With the right tokens (the client's from the environment) the project runs.
  const std::vector<std::string> env{"ERO_TOKEN=client-secret-4f1c"};
  const Output submitted = Ero(dir, {"submit", spec.string(), "--server", s}, env);
  ASSERT_EQ(submitted.code, 0) << submitted.text;
  auto worker = Worker(dir, "worker", s, {"--token-file", (dir / "worker.token").string()});
  EXPECT_EQ(Ero(dir, {"watch", "1", "--server", s}, env).code, 0);
  const std::string log = server.log();
  EXPECT_THAT(log, HasSubstr("refused a client call"));
  EXPECT_THAT(log, Not(HasSubstr("client-secret-4f1c")));
  EXPECT_THAT(log, Not(HasSubstr("worker-secret-9b2e")));
}

// TLS: a server with a certificate from a test CA; clients and workers that trust the CA get
// in, plaintext ones do not; an address off loopback needs TLS or an explicit --plaintext.
TEST(FaultTest, TlsServersAcceptOnlyClientsThatTrustThem) {
  const fs::path dir = Scratch("tls");
  const std::string d = dir.string();
  const std::string make =
      "cd " + d + " && openssl req -x509 -newkey rsa:2048 -nodes -keyout ca.key -out ca.pem "
      "-days 2 -subj /CN=ero-test-ca && openssl req -newkey rsa:2048 -nodes -keyout server.key "
      "-out server.csr -subj /CN=localhost && printf 'subjectAltName=IP:127.0.0.1,DNS:localhost' "
      "> ext.cnf && openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial "
      "-out server.pem -days 2 -extfile ext.cnf";
  ASSERT_EQ(std::system((make + " > openssl.log 2>&1").c_str()), 0)
      << "openssl (scripts/setup.sh installs it) could not make the test certificates: "
      << Read(dir / "openssl.log");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "tls" population_size: 6
      generations: 2 evaluation { seconds: 2 })");
  Server server(dir, "server",
                {"--tls-cert", (dir / "server.pem").string(), "--tls-key", (dir / "server.key").string()});
  ASSERT_FALSE(server.address().empty()) << server.log();
  EXPECT_THAT(server.log(), HasSubstr("(TLS"));
  const std::string& s = server.address();
  const std::vector<std::string> tls{"--tls-ca", (dir / "ca.pem").string()};
  std::vector<std::string> submit{"submit", spec.string(), "--server", s};
  submit.insert(submit.end(), tls.begin(), tls.end());
  const Output submitted = Ero(dir, submit);
  ASSERT_EQ(submitted.code, 0) << submitted.text;
  const Output plain = Ero(dir, {"list", "--server", s});
  EXPECT_EQ(plain.code, 3) << plain.text;  // a plaintext client cannot talk to it
  auto worker = Worker(dir, "worker", s, tls);
  std::vector<std::string> watch{"watch", "1", "--server", s};
  watch.insert(watch.end(), tls.begin(), tls.end());
  EXPECT_EQ(Ero(dir, watch).code, 0);
  // Off loopback without TLS: refused unless asked for.
  Process open({ERO_SERVER_BIN, "--listen", "0.0.0.0:0", "--data-dir", (dir / "open").string()},
               dir / "open.log");
  EXPECT_EQ(open.Wait(), 1);
  EXPECT_THAT(Read(dir / "open.log"), HasSubstr("--plaintext on a trusted network"));
}

// Sets a random field of `message` (recursively) to a random, often extreme, value.
void Mutate(google::protobuf::Message& message, std::mt19937_64& rng) {
  using google::protobuf::FieldDescriptor;
  const google::protobuf::Descriptor* d = message.GetDescriptor();
  const google::protobuf::Reflection* r = message.GetReflection();
  if (d->field_count() == 0) return;
  const FieldDescriptor* f = d->field(static_cast<int>(rng() % d->field_count()));
  const double doubles[] = {0.0, -1.0, 1e300, -1e300, std::nan(""), 1e-300, 3.0, 0.5};
  const std::int64_t ints[] = {0, -1, 1, 3, 2147483647, -2147483647, 1000000007};
  const double dv = doubles[rng() % std::size(doubles)];
  const std::int64_t iv = ints[rng() % std::size(ints)];
  if (f->is_repeated()) {
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      google::protobuf::Message* added = r->AddMessage(&message, f);
      for (int i = 0; i < 3; ++i) Mutate(*added, rng);
    } else if (f->cpp_type() == FieldDescriptor::CPPTYPE_STRING) {
      r->AddString(&message, f, std::string(rng() % 300, 'x'));
    } else {
      r->ClearField(&message, f);
    }
    return;
  }
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE: r->SetDouble(&message, f, dv); break;
    case FieldDescriptor::CPPTYPE_FLOAT: r->SetFloat(&message, f, static_cast<float>(dv)); break;
    case FieldDescriptor::CPPTYPE_INT32: r->SetInt32(&message, f, static_cast<std::int32_t>(iv)); break;
    case FieldDescriptor::CPPTYPE_INT64: r->SetInt64(&message, f, iv); break;
    case FieldDescriptor::CPPTYPE_UINT32: r->SetUInt32(&message, f, static_cast<std::uint32_t>(iv)); break;
    case FieldDescriptor::CPPTYPE_UINT64: r->SetUInt64(&message, f, static_cast<std::uint64_t>(iv)); break;
    case FieldDescriptor::CPPTYPE_BOOL: r->SetBool(&message, f, rng() % 2); break;
    case FieldDescriptor::CPPTYPE_ENUM: r->SetEnumValue(&message, f, static_cast<int>(iv % 50)); break;
    case FieldDescriptor::CPPTYPE_STRING: r->SetString(&message, f, std::string(rng() % 40, '?')); break;
    case FieldDescriptor::CPPTYPE_MESSAGE: Mutate(*r->MutableMessage(&message, f), rng); break;
  }
}

// 7. A thousand malformed or random requests, specs among them: the server stays up and
// answers each with an error that says what was wrong.
TEST(FaultTest, AThousandBadRequestsLeaveTheServerUpAndAnswered) {
  const fs::path dir = Scratch("bad_input");
  Server server(dir, "server");
  ASSERT_FALSE(server.address().empty()) << server.log();
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto projects = v1::ProjectService::NewStub(channel);
  auto workers = v1::WorkerService::NewStub(channel);
  grpc::GenericStub generic(channel);
  std::mt19937_64 rng(20261213);
  int invalid_specs = 0, accepted_specs = 0, garbage = 0;
  const auto deadline = [](grpc::ClientContext& c) {
    c.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  };
  for (int i = 0; i < 1000; ++i) {
    grpc::ClientContext context;
    deadline(context);
    grpc::Status status;
    switch (i % 6) {
      case 0: case 1: {  // a spec with random fields set to extreme values
        v1::SubmitProjectRequest request;
        request.mutable_spec()->set_population_size(4);
        request.mutable_spec()->set_generations(1);
        for (int m = 0; m < 1 + static_cast<int>(rng() % 4); ++m) Mutate(*request.mutable_spec(), rng);
        v1::SubmitProjectResponse response;
        status = projects->SubmitProject(&context, request, &response);
        if (status.ok()) {
          ++accepted_specs;  // a valid one after all: removed again at once
          grpc::ClientContext remove;
          deadline(remove);
          v1::ProjectRequest r;
          r.set_project_id(response.project_id());
          v1::ProjectStatus removed;
          EXPECT_TRUE(projects->RemoveProject(&remove, r, &removed).ok());
        } else {
          ++invalid_specs;
          EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
          EXPECT_THAT(status.error_message(), HasSubstr("spec"));
        }
        break;
      }
      case 2: {  // project calls for ids that do not exist
        v1::ProjectRequest request;
        request.set_project_id(rng() | 1u << 20);
        v1::ProjectStatus response;
        status = (rng() % 2) ? projects->PauseProject(&context, request, &response)
                             : projects->GetProject(&context, request, &response);
        EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
        EXPECT_THAT(status.error_message(), HasSubstr("no project"));
        break;
      }
      case 3: {  // worker calls with random contents
        v1::SubmitResultsRequest request;
        for (int m = 0; m < 4; ++m) Mutate(request, rng);
        v1::SubmitResultsResponse response;
        status = workers->SubmitResults(&context, request, &response);
        break;
      }
      case 4: {
        v1::RegisterRequest request;
        Mutate(request, rng);
        v1::RegisterResponse response;
        status = workers->Register(&context, request, &response);
        if (request.protocol_version() != kProtocolVersion) {
          EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
          EXPECT_THAT(status.error_message(), HasSubstr("protocol version"));
        }
        break;
      }
      default: {  // bytes that are no message at all, to any method
        const char* methods[] = {"/ero.v1.ProjectService/SubmitProject",
                                 "/ero.v1.WorkerService/SubmitResults",
                                 "/ero.v1.WorkerService/LeaseTasks"};
        std::string bytes(rng() % 2000, '\0');
        for (char& c : bytes) c = static_cast<char>(rng());
        grpc::Slice slice(bytes);
        grpc::ByteBuffer request(&slice, 1), response;
        std::mutex m;
        std::condition_variable cv;
        bool done = false;
        generic.UnaryCall(&context, methods[rng() % std::size(methods)], {}, &request, &response,
                          [&](grpc::Status s) {
                            std::lock_guard lock(m);
                            status = s;
                            done = true;
                            cv.notify_one();
                          });
        std::unique_lock lock(m);
        cv.wait(lock, [&] { return done; });
        // gRPC itself refuses what does not parse, with its own code; never accepted.
        EXPECT_FALSE(status.ok()) << "request " << i;
        ++garbage;
        continue;
      }
    }
    EXPECT_NE(status.error_code(), grpc::StatusCode::UNAVAILABLE) << "request " << i;
    if (!status.ok()) {
      EXPECT_FALSE(status.error_message().empty()) << "request " << i << " code " << status.error_code();
    }
  }
  EXPECT_GT(invalid_specs, 200);
  EXPECT_GT(garbage, 100);
  // Still up, still answering, and it stops cleanly.
  grpc::ClientContext context;
  v1::ListProjectsResponse list;
  EXPECT_TRUE(projects->ListProjects(&context, {}, &list).ok());
  EXPECT_EQ(list.projects_size(), 0) << accepted_specs << " accepted specs were not removed";
  server.process().Signal(SIGTERM);
  EXPECT_EQ(server.process().Wait(), 0);
}

// Issue 12, item 5: a real full disk (an 8 MB tmpfs under the data dir, filled mid-run). The
// project pauses with the reason (logged, and in `ero status`), nothing is lost, and once there
// is room `ero resume` goes on to exactly the results of an undisturbed run.
TEST(FaultTest, AFullDiskPausesTheProjectAndResumeGoesOnOnceThereIsRoom) {
  // (A run of this test that was killed leaves its disk mounted: unmounted first.)
  const std::string left = (fs::temp_directory_path() / "ero_test_*_full_disk" / "disk").string();
  (void)std::system(fmt::format("for d in {}; do umount -l \"$d\" 2>/dev/null; done", left).c_str());
  const fs::path dir = Scratch("full_disk");
  const fs::path disk = dir / "disk";
  fs::create_directories(disk);
  const int mounted = std::system(
      fmt::format("mount -t tmpfs -o size=8m tmpfs '{}' 2>/dev/null", disk.string()).c_str());
  ASSERT_EQ(mounted, 0) << "this test mounts an 8 MB tmpfs (as root, as the test set-up runs)";
  struct Unmount {
    fs::path at;
    ~Unmount() { (void)std::system(fmt::format("umount -l '{}'", at.string()).c_str()); }
  } unmount{disk};
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "full" population_size: 16
      generations: 30 initial_population: RANDOM evaluation { seconds: 4 })");
  Server server(dir, "server", {}, "127.0.0.1:0", disk / "data");
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  const std::string id = Submit(dir, s, spec);
  auto worker = Worker(dir, "w", s);
  ASSERT_TRUE(WaitForGeneration(dir, s, id, 2));
  // The disk fills up mid-run: the worker is stopped meanwhile, so that the run (a generation
  // takes a few milliseconds here) cannot end before the disk is full.
  worker->Signal(SIGSTOP);
  ASSERT_THAT(Ero(dir, {"status", id, "--server", s}).text, HasSubstr("running"));
  {
    std::ofstream filler(disk / "filler", std::ios::binary);
    const std::string block(64 * 1024, 'x');
    while (filler.write(block.data(), static_cast<std::streamsize>(block.size()))) filler.flush();
  }
  worker->Signal(SIGCONT);
  Output status;
  WaitUntil(60.0, [&] {
    status = Ero(dir, {"status", id, "--server", s});
    return status.text.find("paused") != std::string::npos;
  });
  ASSERT_THAT(status.text, HasSubstr("paused")) << status.text << server.log();
  EXPECT_THAT(status.text, HasSubstr("could not be saved"));
  EXPECT_THAT(server.log(), HasSubstr("could not be saved"));
  // Room again: resumed, it ends as an undisturbed run.
  fs::remove(disk / "filler");
  const Output resumed = Ero(dir, {"resume", id, "--server", s});
  EXPECT_EQ(resumed.code, 0) << resumed.text;
  // (Not `ero watch`, which would wait for ever on a project paused again.)
  WaitUntil(120.0, [&] {
    status = Ero(dir, {"status", id, "--server", s});
    return status.text.find("finished") != std::string::npos;
  });
  ASSERT_THAT(status.text, HasSubstr("finished")) << status.text << server.log();
  EXPECT_EQ(Folder(Download(dir, s, id, "got")), Folder(LocalRun(dir, spec)));
}

}  // namespace
}  // namespace ero
