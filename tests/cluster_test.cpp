// What cluster engines need from the binaries (issue 15): the standard gRPC health service
// (SERVING, then NOT_SERVING on SIGTERM), Prometheus metrics that move during a run, and workers
// that come and go as a scheduler makes them (SIGTERM, SIGKILL after a grace, a late start)
// without changing the results.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <sched.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "common/concurrency/thread_pool.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/metrics_scrape.h"
#include "tests/process_helpers.h"

namespace ero {
namespace {

using namespace ero::proc;  // NOLINT: the helpers are this file's vocabulary
using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;
using ::testing::HasSubstr;

// The health service's answer for the whole server, or UNKNOWN where the call failed.
HealthCheckResponse::ServingStatus Health(const std::string& address) {
  auto stub = grpc::health::v1::Health::NewStub(
      grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
  HealthCheckResponse response;
  if (!stub->Check(&context, HealthCheckRequest(), &response).ok()) {
    return HealthCheckResponse::UNKNOWN;
  }
  return response.status();
}

grpc::Status CheckService(const std::string& address, const std::string& service) {
  auto stub = grpc::health::v1::Health::NewStub(
      grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
  HealthCheckRequest request;
  request.set_service(service);
  HealthCheckResponse response;
  return stub->Check(&context, request, &response);
}

TEST(HealthTest, ServingWhileRunningThenNotServingOnSigterm) {
  const fs::path dir = Scratch("health");
  Server server(dir, "server", {"--drain-seconds", "3", "--health-listen", "127.0.0.1:0"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  std::smatch m;
  const std::string log = server.log();
  ASSERT_TRUE(std::regex_search(log, m, std::regex(R"(health service alone on port ([0-9]+))")))
      << log;
  const std::string health_port = "127.0.0.1:" + m[1].str();
  EXPECT_EQ(Health(server.address()), HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(health_port), HealthCheckResponse::SERVING);
  for (const std::string& address : {server.address(), health_port}) {
    EXPECT_TRUE(CheckService(address, "ero.v1.WorkerService").ok()) << address;
    EXPECT_TRUE(CheckService(address, "ero.v1.ProjectService").ok()) << address;
    EXPECT_EQ(CheckService(address, "no.such.Service").error_code(), grpc::StatusCode::NOT_FOUND)
        << address;
  }
  // The health port serves nothing else: no project passes through it.
  const Output list = Ero(dir, {"list", "--server", health_port});
  EXPECT_NE(list.code, 0) << list.text;

  // A watcher of the health port sees the change as it happens.
  auto stub = grpc::health::v1::Health::NewStub(
      grpc::CreateChannel(health_port, grpc::InsecureChannelCredentials()));
  grpc::ClientContext watch_context;
  watch_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  auto watch = stub->Watch(&watch_context, HealthCheckRequest());
  HealthCheckResponse first;
  ASSERT_TRUE(watch->Read(&first));
  EXPECT_EQ(first.status(), HealthCheckResponse::SERVING);

  server.process().Signal(SIGTERM);
  HealthCheckResponse next;
  ASSERT_TRUE(watch->Read(&next));
  EXPECT_EQ(next.status(), HealthCheckResponse::NOT_SERVING);
  // Through the drain the server answers on both ports, and says it is going.
  EXPECT_TRUE(WaitUntil(
      2.0, [&] { return Health(server.address()) == HealthCheckResponse::NOT_SERVING; },
      std::chrono::milliseconds(20)))
      << server.log();
  EXPECT_EQ(Health(health_port), HealthCheckResponse::NOT_SERVING);
  EXPECT_EQ(server.process().Wait(), 0) << server.log();
  EXPECT_THAT(server.log(), HasSubstr("health NOT_SERVING; stopping in 3 s"));
  EXPECT_THAT(server.log(), HasSubstr("ero-server stopped"));
  // Gone: no answer at all.
  EXPECT_EQ(Health(server.address()), HealthCheckResponse::UNKNOWN);
  EXPECT_EQ(Health(health_port), HealthCheckResponse::UNKNOWN);
}

TEST(MetricsTest, ScrapesSeeTheCountersMoveDuringARun) {
  const fs::path dir = Scratch("metrics");
  Server server(dir, "server", {"--metrics", "127.0.0.1:0"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string url = MetricsUrl(server);
  ASSERT_FALSE(url.empty()) << server.log();

  const Scraped before = Scrape(url);
  EXPECT_EQ(before["ero_workers_connected"], 0);
  EXPECT_EQ(before["ero_tasks_leased_total"], 0);
  EXPECT_EQ(before["ero_results_accepted_total"], 0);
  // The build, as --version says it.
  const Output version = RunToEnd({ERO_SERVER_BIN, "--version"}, dir / "version.log");
  std::smatch v;
  ASSERT_TRUE(std::regex_search(version.text, v,
                                std::regex(R"(ero-server (\S+) \(commit (\S+), protocol (\d+)\))")))
      << version.text;
  EXPECT_EQ(before["ero_build_info{version=\"" + v[1].str() + "\",commit=\"" + v[2].str() +
                   "\",protocol=\"" + v[3].str() + "\"}"],
            1);

  Process worker({ERO_WORKER_BIN, "--server", server.address(), "--threads", "2", "--name", "w"},
                 dir / "w.log");
  ASSERT_TRUE(WaitUntil(20.0, [&] { return Scrape(url)["ero_workers_connected"] == 1; }));
  EXPECT_EQ(Scrape(url)["ero_worker_threads"], 2);

  const fs::path spec = WriteSpec(dir, "spec", R"(name: "metrics" population_size: 20
      generations: 12 initial_population: RANDOM evaluation { seconds: 20 })");
  const Output submitted = Ero(dir, {"submit", spec.string(), "--server", server.address()});
  ASSERT_EQ(submitted.code, 0) << submitted.text;
  const std::string labels = R"({project="1",name="metrics"})";
  // During the run: tasks leased and finished, the project at some generation between.
  Scraped during;
  ASSERT_TRUE(WaitUntil(30.0, [&] {
    during = Scrape(url);
    return during["ero_project_generation" + labels] >= 2;
  }));
  EXPECT_GT(during["ero_tasks_leased_total"], before["ero_tasks_leased_total"]);
  EXPECT_GT(during["ero_results_accepted_total"], 0);
  EXPECT_GT(during["ero_project_tasks_finished_total" + labels], 0);
  EXPECT_GE(during["ero_project_generation_seconds_count" + labels], 2);

  const Output watched = Ero(dir, {"--server", server.address(), "watch", "1"});
  ASSERT_EQ(watched.code, 0) << watched.text;
  const Scraped after = Scrape(url);
  EXPECT_EQ(after["ero_project_state{project=\"1\",name=\"metrics\",state=\"finished\"}"], 1);
  EXPECT_EQ(after["ero_project_generation" + labels], 12);
  // Every result evaluated or, an elite's, carried over from the generation before.
  const double finished = after["ero_project_tasks_finished_total" + labels];
  EXPECT_GT(after["ero_project_tasks_carried_total" + labels], 0);
  EXPECT_EQ(finished + after["ero_project_tasks_carried_total" + labels], 20 * 12);
  // (And each new best's integration check.)
  EXPECT_GT(after["ero_checks_total"], 0);
  EXPECT_EQ(after["ero_results_accepted_total"], finished + after["ero_checks_total"]);
  EXPECT_GE(after["ero_tasks_leased_total"], finished);
  // Calls carry one task or result or more (or none: a long poll that timed out).
  EXPECT_GE(after["ero_lease_calls_total"], 1);
  EXPECT_GE(after["ero_submit_calls_total"], 1);
  EXPECT_LE(after["ero_submit_calls_total"], after["ero_results_accepted_total"]);
  EXPECT_EQ(after["ero_project_tasks_queued" + labels], 0);
  EXPECT_EQ(after["ero_project_tasks_in_flight" + labels], 0);
  EXPECT_GT(after["ero_project_task_seconds_total" + labels],
            during["ero_project_task_seconds_total" + labels]);
  // One histogram observation per generation, the buckets cumulative up to +Inf.
  EXPECT_EQ(after["ero_project_generation_seconds_count" + labels], 12);
  EXPECT_EQ(after[R"(ero_project_generation_seconds_bucket{project="1",name="metrics",le="+Inf"})"],
            12);
  EXPECT_LE(after[R"(ero_project_generation_seconds_bucket{project="1",name="metrics",le="0.1"})"],
            after[R"(ero_project_generation_seconds_bucket{project="1",name="metrics",le="3600"})"]);
  EXPECT_GT(after["ero_project_generation_seconds_sum" + labels], 0);
  bool worker_done = false;
  for (const auto& [name, value] : after.values) {
    if (name.rfind("ero_worker_tasks_done_total{", 0) == 0 && name.find("name=\"w\"") != std::string::npos) {
      EXPECT_EQ(value, finished) << name;
      worker_done = true;
    }
  }
  EXPECT_TRUE(worker_done);
}

TEST(MetricsTest, AnAddressInUseStopsTheServerNamingTheFlag) {
  const fs::path dir = Scratch("metrics_in_use");
  Server first(dir, "first", {"--metrics", "127.0.0.1:0"});
  ASSERT_FALSE(first.address().empty()) << first.log();
  std::smatch m;
  const std::string url = MetricsUrl(first);
  ASSERT_TRUE(std::regex_match(url, m, std::regex(R"(http://(\S+)/metrics)"))) << first.log();
  const Output second = RunToEnd({ERO_SERVER_BIN, "--listen", "127.0.0.1:0", "--data-dir",
                                  (dir / "second-data").string(), "--metrics", m[1].str()},
                                 dir / "second.log");
  EXPECT_EQ(second.code, 9) << second.text;
  EXPECT_THAT(second.text, HasSubstr("--metrics " + m[1].str() + ": cannot listen there"));
}

// Issue 16: one lease call fills all of a worker's threads and its prefetch (fewer calls than
// tasks), results go back in batches, and the results are those of `ero run`.
TEST(BatchTest, AWorkerLeasesForAllItsThreadsInOneCall) {
  const fs::path dir = Scratch("batch");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "batch" population_size: 24
      generations: 6 initial_population: RANDOM evaluation { seconds: 20 })");
  const Output local =
      Ero(dir, {"run", spec.string(), "--out", (dir / "local").string(), "--quiet"});
  ASSERT_EQ(local.code, 0) << local.text;
  Server server(dir, "server", {"--no-backups", "--metrics", "127.0.0.1:0"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  Process worker({ERO_WORKER_BIN, "--server", server.address(), "--threads", "4", "--name", "w"},
                 dir / "w.log");
  const Output submitted = Ero(dir, {"submit", spec.string(), "--server", server.address()});
  ASSERT_EQ(submitted.code, 0) << submitted.text;
  const Output watched = Ero(dir, {"--server", server.address(), "watch", "1"});
  ASSERT_EQ(watched.code, 0) << watched.text;
  const Scraped metrics = Scrape(MetricsUrl(server));
  // Every result leased once or, an elite's, carried over from the generation before.
  const double carried = metrics[R"(ero_project_tasks_carried_total{project="1",name="batch"})"];
  EXPECT_GT(carried, 0);
  EXPECT_EQ(metrics["ero_tasks_leased_total"] + carried, 24 * 6);
  // One task per call would make them equal; the first call of each generation carries 6.
  EXPECT_LT(metrics["ero_lease_calls_total"], metrics["ero_tasks_leased_total"]);
  EXPECT_LE(metrics["ero_submit_calls_total"], metrics["ero_results_accepted_total"]);
  const fs::path got = dir / "got";
  const Output downloaded =
      Ero(dir, {"download", "1", "-o", got.string(), "--server", server.address()});
  ASSERT_EQ(downloaded.code, 0) << downloaded.text;
  EXPECT_EQ(Folder(got), Folder(dir / "local"));
}

// Issue 16, hand-overs: one worker leases a whole generation of three (one running, two
// waiting); a second, started once it has, takes over the task leased last, and the first,
// told in the answer to its first results, never starts it. The results are ero run's.
TEST(HandOverTest, AWorkerStartedLateTakesOverATaskWaitingOnAnother) {
  const fs::path dir = Scratch("hand_over");
  // Random creatures of 2, 4 and 5 parts tested for half an hour each: seconds apiece.
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "hand_over" population_size: 3
      generations: 1 initial_population: RANDOM
      evaluation { seconds: 1800 check { substeps: 0 } })");
  const Output local =
      Ero(dir, {"run", spec.string(), "--out", (dir / "local").string(), "--quiet"});
  ASSERT_EQ(local.code, 0) << local.text;
  Server server(dir, "server", {"--no-backups", "--metrics", "127.0.0.1:0"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  const Output submitted = Ero(dir, {"submit", spec.string(), "--server", server.address()});
  ASSERT_EQ(submitted.code, 0) << submitted.text;
  Process first({ERO_WORKER_BIN, "--server", server.address(), "--threads", "1", "--name", "a"},
                dir / "a.log");
  const std::string url = MetricsUrl(server);
  for (int i = 0; i < 200 && Scrape(url)["ero_tasks_leased_total"] < 3; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  ASSERT_EQ(Scrape(url)["ero_tasks_leased_total"], 3) << "the first worker holds them all";
  Process second({ERO_WORKER_BIN, "--server", server.address(), "--threads", "1", "--name", "b"},
                 dir / "b.log");
  const Output watched = Ero(dir, {"--server", server.address(), "watch", "1"});
  ASSERT_EQ(watched.code, 0) << watched.text;
  const Scraped metrics = Scrape(url);
  // (Done with it while the first still runs its first, the second takes the other waiting
  // too: that one the first starts before it hears, and both run it.)
  EXPECT_GE(metrics["ero_tasks_handed_over_total"], 1);
  EXPECT_LE(metrics["ero_tasks_handed_over_total"], 2);
  EXPECT_EQ(metrics["ero_results_accepted_total"], 3);
  const fs::path got = dir / "got";
  const Output downloaded =
      Ero(dir, {"download", "1", "-o", got.string(), "--server", server.address()});
  ASSERT_EQ(downloaded.code, 0) << downloaded.text;
  EXPECT_EQ(Folder(got), Folder(dir / "local"));
  // The first worker leaves the task leased last: it reaches it after hearing it was taken over
  // ("task N was taken over by another worker"), or had started it just before it heard, and
  // stops it midway ("task N stopped midway: taken over by another worker"). Without hand-overs
  // it would have run it: nothing to log.
  const std::string left = "taken over by another worker";
  for (int i = 0; i < 900 && Read(dir / "a.log").find(left) == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_THAT(Read(dir / "a.log"), HasSubstr(left));
}

// A task taken back while it runs (its project removed) is stopped midway: the worker's thread is
// free at its next heartbeat, not once the evaluation would have ended (here: hundreds of hours
// of learning trials). Without the stop the second project would wait for it.
TEST(StopTest, AWorkerStopsMidwayAnEvaluationTheServerTookBack) {
  const fs::path dir = Scratch("stop_midway");
  // The hand-over test's creatures (2, 4 and 5 parts), each with a thousand trials of an hour.
  const fs::path endless = WriteSpec(dir, "endless", R"(name: "endless" population_size: 3
      generations: 1 initial_population: RANDOM evaluation { seconds: 3600
      learning { enabled: true steps: 1000 step_seconds: 3600 } })");
  const fs::path quick = WriteSpec(dir, "quick", R"(name: "quick" population_size: 4
      generations: 1 initial_population: RANDOM evaluation { seconds: 1 })");
  Server server(dir, "server",
                {"--no-backups", "--heartbeat-seconds", "0.5", "--metrics", "127.0.0.1:0"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  const Output submitted = Ero(dir, {"submit", endless.string(), "--server", s});
  ASSERT_EQ(submitted.code, 0) << submitted.text;
  auto worker = Worker(dir, "w", s);
  const std::string url = MetricsUrl(server);
  ASSERT_TRUE(WaitUntil(30.0, [&] { return Scrape(url)["ero_tasks_leased_total"] >= 3; }))
      << "the worker never leased the project's tasks";
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // its thread starts the first
  ASSERT_EQ(Ero(dir, {"remove", "1", "--server", s}).code, 0);
  const std::string stopped = "stopped midway: taken back by the server";
  EXPECT_TRUE(WaitUntil(30.0, [&] { return Read(dir / "w.log").find(stopped) != std::string::npos; }))
      << Read(dir / "w.log");
  const Output next = Ero(dir, {"submit", quick.string(), "--server", s});
  ASSERT_EQ(next.code, 0) << next.text;
  EXPECT_TRUE(WaitUntil(60.0, [&] { return Scrape(url)["ero_results_accepted_total"] >= 4; }))
      << "the worker's thread was not free for the next project";
}

// A worker stopped the way Slurm and Kubernetes stop one whose grace is too short (SIGTERM,
// SIGKILL 100 ms later, mid-task) and another started late: the results are ero run's.
TEST(WorkerChurnTest, KilledAfterAGraceAndStartedLateLosesNothing) {
  const fs::path dir = Scratch("churn");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "churn" population_size: 16
      generations: 10 initial_population: RANDOM evaluation { seconds: 20 })");
  const Output local = Ero(dir, {"run", spec.string(), "--out", (dir / "local").string(), "--quiet"});
  ASSERT_EQ(local.code, 0) << local.text;

  // No backups: the dead worker's tasks come back by their leases running out.
  Server server(dir, "server",
                {"--lease-seconds", "2", "--heartbeat-seconds", "0.5", "--no-backups", "--metrics",
                 "127.0.0.1:0"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  auto doomed = Worker(dir, "doomed", server.address(), {"--stop-grace", "30"});
  auto steady = Worker(dir, "steady", server.address());
  const Output submitted = Ero(dir, {"submit", spec.string(), "--server", server.address()});
  ASSERT_EQ(submitted.code, 0) << submitted.text;
  ASSERT_TRUE(WaitUntil(30.0, [&] {
    const Output status = Ero(dir, {"status", "1", "--json", "--server", server.address()});
    std::smatch g;
    return std::regex_search(status.text, g, std::regex(R"("generation": ([0-9]+))")) &&
           std::stoi(g[1]) >= 2;
  }));
  // Stopped while it holds a task (as a node too loaded to act on SIGTERM in time), then
  // SIGTERM and, 100 ms later, SIGKILL: it dies holding its leases.
  const std::regex doomed_row(R"(\s+doomed\s+\d+\s+(\d+))");
  bool held = false;
  for (int attempt = 0; attempt < 100 && !held; ++attempt) {
    doomed->Signal(SIGSTOP);
    const Output workers = Ero(dir, {"workers", "--server", server.address()});
    std::smatch row;
    held = std::regex_search(workers.text, row, doomed_row) && std::stoi(row[1]) > 0;
    if (!held) {
      doomed->Signal(SIGCONT);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ASSERT_TRUE(held) << "the doomed worker never held a task";
  doomed->Signal(SIGTERM);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  doomed->Signal(SIGKILL);
  EXPECT_EQ(doomed->Wait(), 128 + SIGKILL);
  auto late = Worker(dir, "late", server.address());
  const Output watched = Ero(dir, {"--server", server.address(), "watch", "1"});
  ASSERT_EQ(watched.code, 0) << watched.text;
  const Output workers = Ero(dir, {"workers", "--server", server.address()});
  std::smatch done;
  ASSERT_TRUE(std::regex_search(workers.text, done, std::regex(R"(\s+late\s+\d+\s+\d+\s+(\d+))")))
      << workers.text;
  EXPECT_GT(std::stoi(done[1]), 0) << "the late worker joined no generation:\n" << workers.text;
  const fs::path got = dir / "got";
  const Output downloaded = Ero(dir, {"download", "1", "-o", got.string(), "--server",
                                      server.address()});
  ASSERT_EQ(downloaded.code, 0) << downloaded.text;
  EXPECT_EQ(Folder(got), Folder(dir / "local"));
  // Its tasks came back when their leases ran out, as the log and the metrics say.
  EXPECT_THAT(server.log(), HasSubstr("leases expired: their tasks are queued again"));
  const std::string url = MetricsUrl(server);
  ASSERT_FALSE(url.empty()) << server.log();
  const Scraped metrics = Scrape(url);
  EXPECT_GE(metrics["ero_tasks_expired_total"], 1);
  EXPECT_EQ(metrics["ero_tasks_duplicated_total"], 0);  // --no-backups
  EXPECT_EQ(metrics["ero_tasks_failed_total"], 0);
  EXPECT_EQ(metrics["ero_results_accepted_total"] - metrics["ero_checks_total"] +
                metrics[R"(ero_project_tasks_carried_total{project="1",name="churn"})"],
            16 * 10);
}

}  // namespace
}  // namespace ero

namespace ero {
namespace {

// Threads by default = the cores a worker may use: a container's CPU limit (cgroup quota) and a
// Slurm job's or taskset's CPU set.
TEST(CpuLimitTest, TheCgroupQuotaRoundsUpToThreads) {
  EXPECT_EQ(ThreadPool::ThreadsOfCpuMax("max 100000"), 0);
  EXPECT_EQ(ThreadPool::ThreadsOfCpuMax("100000 100000"), 1);
  EXPECT_EQ(ThreadPool::ThreadsOfCpuMax("150000 100000"), 2);
  EXPECT_EQ(ThreadPool::ThreadsOfCpuMax("50000 100000"), 1);
  EXPECT_EQ(ThreadPool::ThreadsOfCpuMax("1600000 100000"), 16);
  EXPECT_EQ(ThreadPool::ThreadsOfCpuMax("-1 100000"), 0);  // cgroup v1's "no limit"
  EXPECT_EQ(ThreadPool::ThreadsOfCpuMax(""), 0);
  EXPECT_EQ(ThreadPool::ThreadsOfCpuMax("lots of cores"), 0);
  EXPECT_GE(ThreadPool::HardwareThreads(), 1);
}

TEST(CpuLimitTest, AWorkerOnOneCpuOfTheSetRunsOneThread) {
  const fs::path dir = Scratch("cpu_set");
  Server server(dir, "server");
  ASSERT_FALSE(server.address().empty()) << server.log();
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  int cpu = 0;
  while (!CPU_ISSET(cpu, &set)) ++cpu;  // the first CPU this test may use
  Process pinned({"/usr/bin/taskset", "-c", std::to_string(cpu), ERO_WORKER_BIN, "--server",
                  server.address(), "--name", "pinned"},
                 dir / "pinned.log");
  EXPECT_TRUE(WaitUntil(20.0, [&] {
    return server.log().find("'pinned' registered") != std::string::npos;
  })) << Read(dir / "pinned.log");
  EXPECT_THAT(server.log(), HasSubstr("'pinned' registered from"));
  EXPECT_THAT(server.log(), HasSubstr("with 1 threads"));
}

}  // namespace
}  // namespace ero
