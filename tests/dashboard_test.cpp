// The live dashboard (server/http/dashboard.h) through a real ero-server (ServerApp) and real
// HTTP: its endpoints, its token, its event stream, and in headless Chromium the page showing
// a new generation within 2 s of its end.
#include "http/dashboard.h"

#include <httplib.h>

#include <chrono>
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

#include "browser.h"
#include "ero/v1/service.grpc.pb.h"
#include "io/csv.h"
#include "rpc/server_app.h"
#include "rpc/task_codec.h"
#include "sim/evaluation.h"
#include "test_files.h"

namespace ero {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using proc::Read;
using proc::Scratch;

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

  // Evaluates the tasks of project 1's generation in progress one by one, as ero-worker does,
  // until that generation has finished; false when there was none.
  bool EvaluateQueued(std::uint64_t worker) {
    bool any = false;
    const StatusOr<v1::ProjectStatus> start = app_->scheduler().Get(1);
    if (!start.ok()) return false;
    for (;;) {
      const StatusOr<v1::ProjectStatus> now = app_->scheduler().Get(1);
      if (!now.ok() || now->generation() != start->generation()) return any;
      grpc::ClientContext context;
      v1::LeaseRequest lease;
      lease.set_worker_id(worker);
      lease.set_max_tasks(1);
      v1::LeaseResponse leased;
      EXPECT_TRUE(workers_->LeaseTasks(&context, lease, &leased).ok());
      if (leased.tasks_size() == 0) return any;
      any = true;
      v1::SubmitResultsRequest submit;
      submit.set_worker_id(worker);
      for (const v1::Task& task : leased.tasks()) {
        StatusOr<DecodedTask> decoded = DecodeTask(task);
        EXPECT_TRUE(decoded.ok());
        v1::TaskResult* r = submit.add_results();
        r->set_task_id(task.task_id());
        *r->mutable_result() = ToProto(Evaluate(decoded->genome, decoded->options, decoded->seed));
      }
      grpc::ClientContext submit_context;
      v1::SubmitResultsResponse response;
      EXPECT_TRUE(workers_->SubmitResults(&submit_context, submit, &response).ok());
    }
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

  auto page = http_->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_THAT(page->body, HasSubstr("EroDashboard.mount"));
  auto projects = http_->Get("/api/projects");
  ASSERT_TRUE(projects);
  EXPECT_EQ(projects->status, 200);
  EXPECT_THAT(projects->body, HasSubstr("\"name\":\"dash\""));
  auto workers = http_->Get("/api/workers");
  ASSERT_TRUE(workers);
  EXPECT_THAT(workers->body, HasSubstr("\"name\":\"dashboard-test\""));
  auto stats = http_->Get("/api/projects/1");
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->status, 200);
  EXPECT_THAT(stats->body, HasSubstr("\"generations\":[{\"generation\":0"));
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
  auto missing = http_->Get("/api/projects/99/run");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_THAT(missing->body, HasSubstr("no project 99"));
  auto huge = http_->Get("/api/projects/99999999999999999999999");
  ASSERT_TRUE(huge);
  EXPECT_EQ(huge->status, 404);
  auto bad = http_->Get("/api/projects/1/wait?generation=x");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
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
  auto none = http_->Get("/api/projects");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 401);
  EXPECT_THAT(none->body, HasSubstr("?token=TOKEN"));
  auto wrong = http_->Get("/api/projects?token=nope");
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 401);
  EXPECT_THAT(wrong->body, HasSubstr("wrong token"));
  auto page = http_->Get("/?token=dash-token");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  auto header = http_->Get("/api/projects", {{"Authorization", "Bearer dash-token"}});
  ASSERT_TRUE(header);
  EXPECT_EQ(header->status, 200);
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
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // its first drawing settles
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
}

}  // namespace
}  // namespace ero
