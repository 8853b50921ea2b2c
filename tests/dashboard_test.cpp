// The live dashboard (server/http/dashboard.h) through a real ero-server (ServerApp) and real
// HTTP: its endpoints, its token, its event stream, and in headless Chromium the page showing
// a new generation within 2 s of its end.
#include "server/http/dashboard.h"

#include <httplib.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <future>
#include <iostream>
#include <mutex>
#include <thread>

#include <gmock/gmock.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "client/commands/local_run.h"
#include "common/io/csv.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/rpc/task_codec.h"
#include "common/spec/spec_text.h"
#include "ero/v1/results.pb.h"
#include "ero/v1/service.grpc.pb.h"
#include "server/project/project_spec.h"
#include "server/rpc/server_app.h"
#include "tests/browser.h"
#include "tests/test_files.h"
#include "worker/sim/evaluation.h"
#include "worker/sim/replay_recorder.h"

namespace ero {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using proc::Read;
using proc::Scratch;
using proc::Unbase64;

double UnixMillis() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

class DashboardTest : public ::testing::Test {
 protected:
  void Start(const std::string& client_token = "") {
    dir_ = Scratch(::testing::UnitTest::GetInstance()->current_test_info()->name());
    ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.http = "127.0.0.1:0";
    options.data_dir = dir_ / "data";
    options.tokens.client = client_token;
    StatusOr<std::unique_ptr<ServerApp>> app = ServerApp::Start(options);
    ASSERT_TRUE(app.ok()) << app.status().message();
    app_ = *std::move(app);
    ASSERT_NE(app_->dashboard(), nullptr);
    auto channel = grpc::CreateChannel(app_->address(), grpc::InsecureChannelCredentials());
    projects_ = v1::ProjectService::NewStub(channel);
    workers_ = v1::WorkerService::NewStub(channel);
    http_ = std::make_unique<httplib::Client>("127.0.0.1", app_->dashboard()->port());
    http_->set_read_timeout(30, 0);
  }
  void TearDown() override {
    if (app_) app_->Shutdown(1.0);
  }

  std::uint64_t Submit(const std::string& text, const std::string& token = "") {
    v1::ProjectSpec spec;
    EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(text, &spec));
    grpc::ClientContext context;
    if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
    v1::SubmitProjectRequest request;
    *request.mutable_spec() = spec;
    v1::SubmitProjectResponse response;
    const grpc::Status status = projects_->SubmitProject(&context, request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.project_id();
  }

  std::uint64_t Register() {
    grpc::ClientContext context;
    v1::RegisterRequest request;
    request.set_protocol_version(kProtocolVersion);
    request.set_name("dashboard-test");
    request.set_threads(1);
    v1::RegisterResponse response;
    EXPECT_TRUE(workers_->Register(&context, request, &response).ok());
    return response.worker_id();
  }

  // Leases one task and returns its result as ero-worker does (a replay task recorded, unless
  // `record` is false: a worker older than replays); false when none was queued.
  bool EvaluateOne(std::uint64_t worker, bool record = true) {
    grpc::ClientContext context;
    v1::LeaseRequest lease;
    lease.set_worker_id(worker);
    lease.set_max_tasks(1);
    v1::LeaseResponse leased;
    EXPECT_TRUE(workers_->LeaseTasks(&context, lease, &leased).ok());
    if (leased.tasks_size() == 0) return false;
    v1::SubmitResultsRequest submit;
    submit.set_worker_id(worker);
    for (const v1::Task& task : leased.tasks()) {
      StatusOr<DecodedTask> decoded = DecodeTask(task);
      EXPECT_TRUE(decoded.ok());
      v1::TaskResult* r = submit.add_results();
      r->set_task_id(task.task_id());
      EvaluationResult result;
      if (decoded->replay_steps_per_frame > 0 && record) {
        *r->mutable_replay() = RecordTest(decoded->genome, decoded->options, decoded->seed,
                                          decoded->replay_steps_per_frame, "", &result);
      } else {
        result = Evaluate(decoded->genome, decoded->options, decoded->seed);
      }
      *r->mutable_result() = ToProto(result);
    }
    grpc::ClientContext submit_context;
    v1::SubmitResultsResponse response;
    EXPECT_TRUE(workers_->SubmitResults(&submit_context, submit, &response).ok());
    return true;
  }

  // Evaluates the tasks of project 1's generation in progress one by one, as ero-worker does,
  // until that generation has finished; false when there was none.
  bool EvaluateQueued(std::uint64_t worker) {
    bool any = false;
    const StatusOr<v1::ProjectStatus> start = app_->scheduler().Get(1);
    if (!start.ok()) return false;
    for (;;) {
      const StatusOr<v1::ProjectStatus> now = app_->scheduler().Get(1);
      if (!now.ok() || now->generation() != start->generation()) return any;
      if (!EvaluateOne(worker)) return any;
      any = true;
    }
  }

  // GET `path`: it must answer `status`, with `text` in its body when given; returns the body.
  std::string Expect(const std::string& path, int status, const std::string& text = "",
                     const httplib::Headers& headers = {}) {
    const httplib::Result answer = http_->Get(path, headers);
    EXPECT_TRUE(answer) << path;
    if (!answer) return "";
    EXPECT_EQ(answer->status, status) << path << ": " << answer->body;
    if (!text.empty()) {
      EXPECT_THAT(answer->body, HasSubstr(text)) << path;
    }
    return answer->body;
  }

  // GET `path` on another connection while `worker` serves what is queued, until it answers.
  httplib::Result GetServed(const std::string& path, std::uint64_t worker, bool record = true) {
    std::future<httplib::Result> answer = std::async(std::launch::async, [&] {
      httplib::Client c("127.0.0.1", app_->dashboard()->port());
      c.set_read_timeout(60, 0);
      return c.Get(path);
    });
    while (answer.wait_for(std::chrono::milliseconds(20)) != std::future_status::ready) {
      EvaluateOne(worker, record);
    }
    return answer.get();
  }

  // The project's finished generations, waiting up to 30 s for `at_least`.
  int Generations(std::uint64_t id, int at_least) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    for (;;) {
      const StatusOr<v1::ProjectStatus> s = app_->scheduler().Get(id);
      const int g = s.ok() ? static_cast<int>(s->generation()) : -1;
      if (g >= at_least || std::chrono::steady_clock::now() > deadline) return g;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  fs::path dir_;
  std::unique_ptr<ServerApp> app_;
  std::unique_ptr<v1::ProjectService::Stub> projects_;
  std::unique_ptr<v1::WorkerService::Stub> workers_;
  std::unique_ptr<httplib::Client> http_;
};

const char* kSpec = R"(name: "dash" population_size: 8 generations: 4
                       evaluation { seconds: 1 } search { objective: NOVELTY })";

TEST_F(DashboardTest, EndpointsServeTheServersState) {
  Start();
  const std::uint64_t id = Submit(kSpec);
  const std::uint64_t worker = Register();
  ASSERT_TRUE(EvaluateQueued(worker));
  ASSERT_GE(Generations(id, 1), 1);

  Expect("/", 200, "EroDashboard.mount");
  auto projects = http_->Get("/api/projects");
  ASSERT_TRUE(projects);
  EXPECT_EQ(projects->status, 200);
  EXPECT_THAT(projects->body, HasSubstr("\"name\":\"dash\""));
  auto workers = http_->Get("/api/workers");
  ASSERT_TRUE(workers);
  EXPECT_THAT(workers->body, HasSubstr("\"name\":\"dashboard-test\""));
  Expect("/api/projects/1", 200, "\"generations\":[{\"generation\":0");
  // The graphs' data holds the results folder's numbers.
  auto run = http_->Get("/api/projects/1/run");
  ASSERT_TRUE(run);
  ASSERT_EQ(run->status, 200) << run->body;
  google::protobuf::Struct data;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(run->body, &data).ok());
  const auto csv = CsvTable::Read(dir_ / "data" / "projects" / "1" / "generations.csv");
  ASSERT_TRUE(csv.ok()) << csv.status().message();
  const auto& best = data.fields().at("generations").struct_value().fields().at("best_fitness");
  ASSERT_EQ(best.list_value().values_size(), csv->rows());
  EXPECT_EQ(best.list_value().values(0).number_value(), (*csv->Numbers("best_fitness"))[0]);
  // Unknown projects and paths are named.
  Expect("/api/projects/99/run", 404, "no project 99");
  Expect("/api/projects/99999999999999999999999", 404);
  Expect("/api/projects/1/wait?generation=x", 400);
  // A long poll answers once the generation asked for has finished.
  std::future<httplib::Result> waited = std::async(std::launch::async, [&] {
    httplib::Client c("127.0.0.1", app_->dashboard()->port());
    c.set_read_timeout(60, 0);
    return c.Get("/api/projects/1/wait?generation=1&timeout=30");
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (app_->dashboard()->waiting() == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(app_->dashboard()->waiting(), 1);
  EXPECT_EQ(waited.wait_for(std::chrono::milliseconds(300)), std::future_status::timeout);
  ASSERT_TRUE(EvaluateQueued(worker));
  httplib::Result answer = waited.get();
  ASSERT_TRUE(answer);
  EXPECT_THAT(answer->body, HasSubstr("\"generation\":2"));
}

TEST_F(DashboardTest, TheEventStreamSendsTheProjectsAndEveryChange) {
  Start();
  const std::uint64_t id = Submit(kSpec);
  const std::uint64_t worker = Register();
  std::mutex mutex;
  std::string received;
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    httplib::Client c("127.0.0.1", app_->dashboard()->port());
    c.Get("/api/events", [&](const char* data, std::size_t size) {
      std::lock_guard lock(mutex);
      received.append(data, size);
      return !stop.load();
    });
  });
  auto has = [&](const std::string& text) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      {
        std::lock_guard lock(mutex);
        if (received.find(text) != std::string::npos) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  };
  EXPECT_TRUE(has("\"generation\":0,")) << received;
  ASSERT_TRUE(EvaluateQueued(worker));
  ASSERT_GE(Generations(id, 1), 1);
  EXPECT_TRUE(has("\"generation\":1,")) << received;
  EXPECT_TRUE(has("data: {\"server_ms\":"));
  stop = true;
  ASSERT_TRUE(EvaluateQueued(worker));  // one more event, so the reader sees stop
  reader.join();
}

TEST_F(DashboardTest, TheClientTokenIsRequired) {
  Start("dash-token");
  Expect("/api/projects", 401, "?token=TOKEN");
  Expect("/api/projects?token=nope", 401, "wrong token");
  Expect("/?token=dash-token", 200);
  Expect("/api/projects", 200, "", {{"Authorization", "Bearer dash-token"}});
}

// The replay of a generation's best comes from a worker (a replay task), as the run evaluated
// it: it ends where the recorded individual ended.
TEST_F(DashboardTest, ReplaysAreRecordedByAWorkerAndEndWhereTheRunSaid) {
  Start();
  const std::uint64_t id = Submit(kSpec);
  const std::uint64_t worker = Register();
  ASSERT_TRUE(EvaluateQueued(worker));
  ASSERT_GE(Generations(id, 1), 1);
  const long leased = app_->scheduler().counters().leased;

  httplib::Result replay = GetServed("/api/projects/1/replay?generation=0", worker);
  ASSERT_TRUE(replay);
  ASSERT_EQ(replay->status, 200) << replay->body;
  EXPECT_EQ(app_->scheduler().counters().leased, leased) << "a replay is no evaluation task";
  google::protobuf::Struct data;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(replay->body, &data).ok());
  const auto& meta = data.fields().at("replay").struct_value().fields();
  EXPECT_THAT(meta.at("title").string_value(), HasSubstr("dash, generation 0"));
  EXPECT_TRUE(meta.at("has_recorded_fitness").bool_value());
  // The last centre of mass is the recorded individual's final centre.
  const StatusOr<std::string> text = ReadTextFile(dir_ / "data" / "projects" / "1" / "best" / "gen_0000.json");
  ASSERT_TRUE(text.ok());
  v1::IndividualRecord record;
  ASSERT_TRUE(ParseJson(*text, &record).ok());
  const auto& result = meta.at("result").struct_value().fields();
  EXPECT_EQ(result.at("fitness").number_value(), record.fitness());
  EXPECT_EQ(meta.at("recorded_fitness").number_value(), record.fitness());
  const std::string com = data.fields().at("centre_of_mass").string_value();
  const std::string bytes = Unbase64(com);
  ASSERT_GE(bytes.size(), 12u);
  float last[3];
  std::memcpy(last, bytes.data() + bytes.size() - 12, 12);
  EXPECT_NEAR(last[0], record.evaluations(0).final_centre().x(), 1e-4);
  EXPECT_NEAR(last[1], record.evaluations(0).final_centre().y(), 1e-4);
  EXPECT_NEAR(last[2], record.evaluations(0).final_centre().z(), 1e-4);

  // Asked again, it is served without a worker.
  auto again = http_->Get("/api/projects/1/replay?generation=0&timeout=1");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 200);
  EXPECT_EQ(again->body, replay->body);
  // Without a generation: the last finished one's.
  httplib::Result latest = GetServed("/api/projects/1/replay", worker);
  ASSERT_TRUE(latest);
  EXPECT_EQ(latest->status, 200);
  // What cannot be replayed is named.
  Expect("/api/projects/1/replay?generation=7", 404, "no best individual of generation 7");
  Expect("/api/projects/1/replay?generation=0&environment=3", 400, "environment: project 1 has 1");
  Expect("/api/projects/99/replay", 404);
  ASSERT_TRUE(EvaluateQueued(worker));
  ASSERT_GE(Generations(id, 2), 2);
  // No worker: the request says so and the task stays queued.
  Expect("/api/projects/1/replay?generation=1&timeout=0.3", 503, "no worker has recorded the replay yet");
  // A worker that cannot record (older than replays) returns plain results: after the
  // attempts allowed, the request says why and the run is not disturbed.
  httplib::Result old = GetServed("/api/projects/1/replay?generation=1", worker, /*record=*/false);
  ASSERT_TRUE(old);
  EXPECT_EQ(old->status, 503);
  EXPECT_THAT(old->body, HasSubstr("without a recording")) << old->body;
  EXPECT_EQ(app_->scheduler().Get(id)->state(), v1::PROJECT_RUNNING);
}

// `ero run --http`: the run's own worker threads record replays between evaluations, and the
// run's results are the same as without anyone watching.
TEST(EmbeddedDashboardTest, TheRunsThreadsRecordReplaysAndTheResultsDoNotChange) {
  const fs::path dir = Scratch("embedded_replay");
  const StatusOr<v1::ProjectSpec> spec = ParseSpec(
      R"(name: "embedded" population_size: 8 generations: 3 initial_population: RANDOM
         evaluation { seconds: 2 })");
  ASSERT_TRUE(spec.ok());
  const StatusOr<ProjectOptions> options = ProjectFromSpec(*spec);
  ASSERT_TRUE(options.ok()) << options.status().message();
  ThreadPool pool(2);
  int port = 0;
  LocalRunExtras extras;
  extras.http = "127.0.0.1:0";
  extras.dashboard_started = [&](const std::string& url) {
    port = std::stoi(url.substr(url.rfind(':') + 1));
  };
  // When generation 0 has finished, its best is asked for, and the run waits for the answer
  // (its worker threads, idle meanwhile, are the only ones that can record it).
  int status = 0;
  std::string body;
  const Progress progress = [&](const GenerationRecord& record, double) {
    if (record.generation != 0) return;
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(60, 0);
    if (httplib::Result r = c.Get("/api/projects/1/replay?generation=0")) {
      status = r->status;
      body = r->body;
    }
  };
  const StatusOr<RunSummary> watched =
      RunLocally(*options, dir / "watched", FolderPolicy{}, pool, progress, &extras);
  ASSERT_TRUE(watched.ok()) << watched.status().message();
  ASSERT_EQ(status, 200) << body;
  EXPECT_THAT(body, HasSubstr("\"title\":\"embedded, generation 0: the best"));
  const StatusOr<RunSummary> alone = RunLocally(*options, dir / "alone", FolderPolicy{}, pool, {});
  ASSERT_TRUE(alone.ok());
  EXPECT_EQ(proc::Folder(dir / "watched"), proc::Folder(dir / "alone"));
}

TEST(DashboardOptionsTest, AddressesThatCannotBeServedAreNamed) {
  Scheduler scheduler(Scheduler::Options{});
  for (const char* bad : {"nonsense", "127.0.0.1:", "127.0.0.1:99999", ":80", "127.0.0.1:8x"}) {
    DashboardOptions options;
    options.listen = bad;
    const auto d = Dashboard::Start(options, scheduler, [](std::uint64_t) { return fs::path(); });
    ASSERT_FALSE(d.ok()) << bad;
    EXPECT_THAT(d.status().message(), HasSubstr("is not host:port")) << bad;
  }
  DashboardOptions tls;
  tls.listen = "127.0.0.1:0";
  tls.tls.cert = "/nonexistent/cert.pem";
  tls.tls.key = "/nonexistent/key.pem";
  const auto d = Dashboard::Start(tls, scheduler, [](std::uint64_t) { return fs::path(); });
  ASSERT_FALSE(d.ok());
  EXPECT_THAT(d.status().message(), HasSubstr("/nonexistent/cert.pem"));
}

// The acceptance of issue 11: the page loads without a console error, and shows a generation
// that finishes while it is open within 2 s of its end.
TEST_F(DashboardTest, ThePageShowsANewGenerationWithinTwoSeconds) {
  ASSERT_TRUE(browser::ChromiumFound()) << browser::Chromium() << " not found";
  Start();
  const std::uint64_t id = Submit(kSpec);
  const std::uint64_t worker = Register();
  ASSERT_TRUE(EvaluateQueued(worker));
  ASSERT_GE(Generations(id, 1), 1);
  // When each generation ends, by the server's scheduler.
  std::mutex mutex;
  std::map<int, double> finished_ms;
  ASSERT_TRUE(app_->scheduler()
                  .Watch(id, [&](const v1::WatchEvent& event) {
                    std::lock_guard lock(mutex);
                    finished_ms.emplace(static_cast<int>(event.status().generation()), UnixMillis());
                  })
                  .ok());

  const std::string url = app_->dashboard_url() + "#selftest=" + std::to_string(id);
  std::future<std::string> dom = std::async(std::launch::async, [&] {
    return browser::DumpDom(url, dir_, false);
  });
  // Once the page is connected and waiting, the next generation is computed.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  while ((app_->dashboard()->event_streams() == 0 || app_->dashboard()->waiting() == 0) &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GT(app_->dashboard()->waiting(), 0) << "the page never connected";
  // It asks for generation 0's replay (a second request waiting): the worker records it first.
  while (app_->dashboard()->waiting() < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(app_->dashboard()->waiting(), 2) << "the page asked for no replay";
  ASSERT_TRUE(EvaluateOne(worker));
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // its first drawing settles
  ASSERT_TRUE(EvaluateQueued(worker));
  ASSERT_GE(Generations(id, 2), 2);

  const std::string json = browser::PreText(dom.get(), "ero-selftest");
  ASSERT_FALSE(json.empty()) << Read(dir_ / "chromium.log").substr(0, 4000);
  google::protobuf::Struct test;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &test).ok()) << json;
  const auto& f = test.fields();
  EXPECT_EQ(f.at("errors").list_value().values_size(), 0) << json;
  EXPECT_EQ(f.at("problem").string_value(), "") << json;
  EXPECT_EQ(f.at("workers_rows").number_value(), 1) << json;
  // The page drew generation 1 (two finished generations) when it ended, in time.
  double shown_at = -1;
  for (const auto& v : f.at("shown").list_value().values()) {
    const auto& entry = v.struct_value().fields();
    if (entry.at("generations").number_value() == 2) shown_at = entry.at("at_ms").number_value();
  }
  ASSERT_GT(shown_at, 0) << json;
  double ended = 0;
  {
    std::lock_guard lock(mutex);
    ASSERT_TRUE(finished_ms.count(2)) << "no event for generation 1's end";
    ended = finished_ms[2];
  }
  std::cout << "the page showed the generation " << shown_at - ended << " ms after its end\n";
  EXPECT_GE(shown_at - ended, -50.0);  // the same clock, read in two processes
  EXPECT_LE(shown_at - ended, 2000.0) << "shown " << shown_at - ended << " ms after its end";
  // Its graphs hold what the results folder holds.
  const auto csv = CsvTable::Read(dir_ / "data" / "projects" / std::to_string(id) / "generations.csv");
  ASSERT_TRUE(csv.ok());
  std::vector<double> best;
  for (const auto& v : f.at("best").list_value().values()) best.push_back(v.number_value());
  const std::vector<double> expected = *csv->Numbers("best_fitness");
  ASSERT_GE(expected.size(), 2u);
  EXPECT_EQ(best, std::vector<double>(expected.begin(), expected.begin() + 2));
  // The compatibility map of the population: a row per individual, zero on the diagonal.
  ASSERT_TRUE(f.count("compatibility") && f.at("compatibility").has_struct_value()) << json;
  const auto& map = f.at("compatibility").struct_value().fields();
  EXPECT_EQ(map.at("rows").number_value(), 8) << json;
  EXPECT_EQ(map.at("diagonal").number_value(), 0) << json;
  // It replayed generation 0's best, recorded by the worker, in 3D.
  ASSERT_TRUE(f.count("replay") && f.at("replay").has_struct_value()) << json;
  const auto& replay = f.at("replay").struct_value().fields();
  EXPECT_EQ(replay.at("generation").number_value(), 0) << json;
  EXPECT_GT(replay.at("frames").number_value(), 1) << json;
  EXPECT_GT(replay.at("creature_pixels").number_value(), 0) << json;
  // (Whether it moves between two moments is the creature page's test: this run's best may
  // lie still.) It ends where the run recorded it ending.
  const StatusOr<std::string> text =
      ReadTextFile(dir_ / "data" / "projects" / std::to_string(id) / "best" / "gen_0000.json");
  ASSERT_TRUE(text.ok());
  v1::IndividualRecord record;
  ASSERT_TRUE(ParseJson(*text, &record).ok());
  const auto& last = replay.at("last_centre_of_mass").list_value();
  ASSERT_EQ(last.values_size(), 3) << json;
  EXPECT_NEAR(last.values(0).number_value(), record.evaluations(0).final_centre().x(), 1e-4);
  EXPECT_NEAR(last.values(1).number_value(), record.evaluations(0).final_centre().y(), 1e-4);
  EXPECT_NEAR(last.values(2).number_value(), record.evaluations(0).final_centre().z(), 1e-4);
}

}  // namespace
}  // namespace ero
