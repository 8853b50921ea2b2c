// Every call of both services through a real server on a loopback port.
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <thread>

#include <gmock/gmock.h>
#include <google/protobuf/text_format.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "tests/test_files.h"

#include "client/commands/local_run.h"
#include "common/evaluation/evaluation_result.h"
#include "common/io/file.h"
#include "common/rpc/task_codec.h"
#include "ero/v1/service.grpc.pb.h"
#include "server/project/project_spec.h"
#include "server/rpc/server_app.h"
#include "worker/sim/evaluation.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using proc::Read;
namespace fs = std::filesystem;
using proc::Folder;

v1::ProjectSpec Spec(const std::string& text) {
  v1::ProjectSpec spec;
  EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(text, &spec)) << text;
  return spec;
}

const char* kSpec = R"(name: "rpc" population_size: 8 generations: 3 initial_population: RANDOM
                       evaluation { seconds: 2 })";

class RpcTest : public ::testing::Test {
 protected:
  void SetUp() override {
    data_ = proc::Scratch(std::string("rpc_") +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(data_);
    StartServer();
  }
  void TearDown() override { app_->Shutdown(1.0); }

  // A server on the data dir (again, after Restart's stop), and stubs for it.
  void StartServer() {
    ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.data_dir = data_;
    options.scheduler.lease_seconds = 30.0;
    StatusOr<std::unique_ptr<ServerApp>> app = ServerApp::Start(options);
    ASSERT_TRUE(app.ok()) << app.status().message();
    app_ = *std::move(app);
    auto channel = grpc::CreateChannel(app_->address(), grpc::InsecureChannelCredentials());
    projects_ = v1::ProjectService::NewStub(channel);
    workers_ = v1::WorkerService::NewStub(channel);
  }
  // Stops the server (it holds its data dir until it is gone), runs `between`, starts another.
  void Restart(const std::function<void()>& between = {}) {
    app_->Shutdown(1.0);
    app_.reset();
    if (between) between();
    StartServer();
  }

  std::uint64_t Submit(const v1::ProjectSpec& spec) {
    grpc::ClientContext context;
    v1::SubmitProjectRequest request;
    *request.mutable_spec() = spec;
    v1::SubmitProjectResponse response;
    const grpc::Status status = projects_->SubmitProject(&context, request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.project_id();
  }

  grpc::Status Get(std::uint64_t id, v1::ProjectStatus* status) {
    grpc::ClientContext context;
    v1::ProjectRequest request;
    request.set_project_id(id);
    return projects_->GetProject(&context, request, status);
  }

  std::uint64_t Register() {
    grpc::ClientContext context;
    v1::RegisterRequest request;
    request.set_protocol_version(kProtocolVersion);
    request.set_name("test");
    request.set_threads(8);
    v1::RegisterResponse response;
    EXPECT_TRUE(workers_->Register(&context, request, &response).ok());
    EXPECT_GT(response.lease_seconds(), response.heartbeat_seconds());
    return response.worker_id();
  }

  grpc::Status Lease(std::uint64_t worker, int max, double wait, v1::LeaseResponse* response) {
    grpc::ClientContext context;
    v1::LeaseRequest request;
    request.set_worker_id(worker);
    request.set_max_tasks(static_cast<std::uint32_t>(max));
    request.set_wait_seconds(wait);
    return workers_->LeaseTasks(&context, request, response);
  }

  // Evaluates tasks as ero-worker does and sends the results; returns (accepted, ignored).
  std::pair<int, int> EvaluateAndSubmit(std::uint64_t worker, const v1::LeaseResponse& leased) {
    v1::SubmitResultsRequest request;
    request.set_worker_id(worker);
    for (const v1::Task& task : leased.tasks()) {
      StatusOr<DecodedTask> decoded = DecodeTask(task);
      EXPECT_TRUE(decoded.ok()) << decoded.status().message();
      v1::TaskResult* r = request.add_results();
      r->set_task_id(task.task_id());
      *r->mutable_result() = ToProto(Evaluate(decoded->genome, decoded->options, decoded->seed));
      r->set_wall_seconds(0.001);
    }
    grpc::ClientContext context;
    v1::SubmitResultsResponse response;
    EXPECT_TRUE(workers_->SubmitResults(&context, request, &response).ok());
    return {static_cast<int>(response.accepted()), static_cast<int>(response.ignored())};
  }

  // Runs every task of every project until none is left.
  void Drain(std::uint64_t worker) {
    for (;;) {
      v1::LeaseResponse leased;
      ASSERT_TRUE(Lease(worker, 5, 0.0, &leased).ok());
      if (leased.tasks_size() == 0) return;
      EvaluateAndSubmit(worker, leased);
    }
  }

  std::map<std::string, std::string> Download(std::uint64_t id, grpc::Status* status) {
    grpc::ClientContext context;
    v1::ProjectRequest request;
    request.set_project_id(id);
    auto reader = projects_->DownloadResults(&context, request);
    std::map<std::string, std::string> files;
    v1::FileChunk chunk;
    while (reader->Read(&chunk)) files[chunk.path()] += chunk.data();
    *status = reader->Finish();
    return files;
  }

  fs::path data_;
  std::unique_ptr<ServerApp> app_;
  std::unique_ptr<v1::ProjectService::Stub> projects_;
  std::unique_ptr<v1::WorkerService::Stub> workers_;
};


TEST_F(RpcTest, AProjectRunsThroughTheServicesAndDownloadsAsEroRunWritesIt) {
  const std::uint64_t id = Submit(Spec(kSpec));
  EXPECT_EQ(id, 1u);
  v1::ProjectStatus status;
  ASSERT_TRUE(Get(id, &status).ok());
  EXPECT_EQ(status.state(), v1::PROJECT_RUNNING);
  EXPECT_EQ(status.tasks_queued(), 8u);
  const std::uint64_t worker = Register();
  Drain(worker);
  ASSERT_TRUE(Get(id, &status).ok());
  EXPECT_EQ(status.state(), v1::PROJECT_FINISHED);
  // 8 x 3 results, the elites' carried over from the generation before (no learning).
  EXPECT_GT(status.tasks_carried(), 0u);
  EXPECT_EQ(status.tasks_finished() + status.tasks_carried(), 24u);
  EXPECT_EQ(status.tasks_generated(), status.tasks_finished());
  EXPECT_EQ(status.last().generation(), 2u);

  grpc::Status download;
  const auto files = Download(id, &download);
  ASSERT_TRUE(download.ok()) << download.error_message();
  // The same folder as `ero run`.
  const fs::path local = data_ / "local";
  ThreadPool pool(2);
  ASSERT_TRUE(RunLocally(*ProjectFromSpec(Spec(kSpec)), local, FolderPolicy{}, pool, nullptr).ok());
  EXPECT_EQ(files, Folder(local));
  EXPECT_TRUE(files.count("best/gen_0002.json"));

  // Statistics and lists.
  {
    grpc::ClientContext context;
    v1::ProjectRequest request;
    request.set_project_id(id);
    v1::ProjectStatistics stats;
    ASSERT_TRUE(projects_->GetStatistics(&context, request, &stats).ok());
    EXPECT_EQ(stats.generations_size(), 3);
    EXPECT_NEAR(stats.simulating_seconds(), static_cast<double>(status.tasks_finished()) * 0.001,
                1e-9);
  }
  {
    grpc::ClientContext context;
    v1::ListProjectsResponse list;
    ASSERT_TRUE(projects_->ListProjects(&context, v1::ListProjectsRequest(), &list).ok());
    ASSERT_EQ(list.projects_size(), 1);
    EXPECT_EQ(list.projects(0).name(), "rpc");
  }
  {
    grpc::ClientContext context;
    v1::ListWorkersResponse list;
    ASSERT_TRUE(projects_->ListWorkers(&context, v1::ListWorkersRequest(), &list).ok());
    ASSERT_EQ(list.workers_size(), 1);
    EXPECT_EQ(list.workers(0).tasks_done(), status.tasks_finished());
  }
}

TEST_F(RpcTest, BadSpecsAreRefusedWithTheFieldNamed) {
  grpc::ClientContext context;
  v1::SubmitProjectRequest request;
  *request.mutable_spec() = Spec("population_size: 1");
  v1::SubmitProjectResponse response;
  grpc::Status status = projects_->SubmitProject(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("spec: population_size: must be in [2, 100000]"));
  // A field this server does not know (a newer client's).
  v1::ProjectSpec spec = Spec(kSpec);
  spec.mutable_evaluation()->GetReflection()->MutableUnknownFields(spec.mutable_evaluation())
      ->AddVarint(999, 1);
  grpc::ClientContext context2;
  *request.mutable_spec() = spec;
  status = projects_->SubmitProject(&context2, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("spec: unknown evaluation: field 999"));
  grpc::ClientContext context3;
  v1::ListProjectsResponse list;
  ASSERT_TRUE(projects_->ListProjects(&context3, v1::ListProjectsRequest(), &list).ok());
  EXPECT_EQ(list.projects_size(), 0);
}

TEST_F(RpcTest, UnknownProjectsAndFinishedProjectsAreNamed) {
  v1::ProjectStatus status;
  grpc::Status s = Get(7, &status);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(s.error_message(), "no project 7");
  for (int call = 0; call < 3; ++call) {
    grpc::ClientContext context;
    v1::ProjectRequest request;
    request.set_project_id(7);
    const grpc::Status r = call == 0   ? projects_->PauseProject(&context, request, &status)
                           : call == 1 ? projects_->ResumeProject(&context, request, &status)
                                       : projects_->RemoveProject(&context, request, &status);
    EXPECT_EQ(r.error_code(), grpc::StatusCode::NOT_FOUND);
  }
  grpc::Status download;
  Download(7, &download);
  EXPECT_EQ(download.error_code(), grpc::StatusCode::NOT_FOUND);
  {
    grpc::ClientContext context;
    v1::ProjectRequest request;
    request.set_project_id(7);
    auto reader = projects_->WatchProject(&context, request);
    v1::WatchEvent event;
    EXPECT_FALSE(reader->Read(&event));
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::NOT_FOUND);
  }
  // Pausing a finished project.
  const std::uint64_t id = Submit(Spec(R"(population_size: 4 generations: 1 evaluation { seconds: 1 })"));
  Drain(Register());
  grpc::ClientContext context;
  v1::ProjectRequest request;
  request.set_project_id(id);
  s = projects_->PauseProject(&context, request, &status);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("is finished: only a running project can be paused"));
}

TEST_F(RpcTest, PauseResumeAndRemove) {
  const std::uint64_t id = Submit(Spec(kSpec));
  const std::uint64_t worker = Register();
  v1::ProjectStatus status;
  {
    grpc::ClientContext context;
    v1::ProjectRequest request;
    request.set_project_id(id);
    ASSERT_TRUE(projects_->PauseProject(&context, request, &status).ok());
    EXPECT_EQ(status.state(), v1::PROJECT_PAUSED);
  }
  v1::LeaseResponse leased;
  ASSERT_TRUE(Lease(worker, 5, 0.0, &leased).ok());
  EXPECT_EQ(leased.tasks_size(), 0);
  {
    grpc::ClientContext context;
    v1::ProjectRequest request;
    request.set_project_id(id);
    ASSERT_TRUE(projects_->ResumeProject(&context, request, &status).ok());
    EXPECT_EQ(status.state(), v1::PROJECT_RUNNING);
  }
  ASSERT_TRUE(Lease(worker, 5, 0.0, &leased).ok());
  ASSERT_EQ(leased.tasks_size(), 5);
  {
    grpc::ClientContext context;
    v1::ProjectRequest request;
    request.set_project_id(id);
    ASSERT_TRUE(projects_->RemoveProject(&context, request, &status).ok());
    EXPECT_EQ(status.state(), v1::PROJECT_REMOVED);
  }
  // The worker hears that its tasks are cancelled; their results are ignored.
  {
    grpc::ClientContext context;
    v1::HeartbeatRequest request;
    request.set_worker_id(worker);
    for (const v1::Task& t : leased.tasks()) request.add_task_ids(t.task_id());
    v1::HeartbeatResponse response;
    ASSERT_TRUE(workers_->Heartbeat(&context, request, &response).ok());
    EXPECT_EQ(response.cancelled_task_ids_size(), 5);
  }
  EXPECT_EQ(EvaluateAndSubmit(worker, leased), std::make_pair(0, 5));
  EXPECT_FALSE(fs::exists(data_ / "projects" / std::to_string(id)));
  EXPECT_EQ(Get(id, &status).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(RpcTest, WorkerCallsCheckTheirInput) {
  {
    grpc::ClientContext context;
    v1::RegisterRequest request;
    request.set_protocol_version(1);  // a worker from before the packed genome (2)
    request.set_threads(1);
    v1::RegisterResponse response;
    const grpc::Status s = workers_->Register(&context, request, &response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
    EXPECT_THAT(s.error_message(), HasSubstr("protocol version 1 is not this server's (2)"));
  }
  {
    grpc::ClientContext context;
    v1::RegisterRequest request;
    request.set_protocol_version(kProtocolVersion);
    request.set_threads(0);
    v1::RegisterResponse response;
    EXPECT_EQ(workers_->Register(&context, request, &response).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
  }
  v1::LeaseResponse leased;
  grpc::Status s = Lease(12345, 1, 0.0, &leased);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(s.error_message(), HasSubstr("unknown worker 12345: register again"));
  const std::uint64_t worker = Register();
  EXPECT_EQ(Lease(worker, 0, 0.0, &leased).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(Lease(worker, 1, 31.0, &leased).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  {
    grpc::ClientContext context;
    v1::HeartbeatRequest request;
    request.set_worker_id(999);
    v1::HeartbeatResponse response;
    EXPECT_EQ(workers_->Heartbeat(&context, request, &response).error_code(),
              grpc::StatusCode::NOT_FOUND);
  }
  // A result for a task that does not exist is counted, not applied.
  {
    grpc::ClientContext context;
    v1::SubmitResultsRequest request;
    request.set_worker_id(worker);
    request.add_results()->set_task_id(424242);
    v1::SubmitResultsResponse response;
    ASSERT_TRUE(workers_->SubmitResults(&context, request, &response).ok());
    EXPECT_EQ(response.ignored(), 1u);
  }
}

TEST_F(RpcTest, LongPollsWaitForWork) {
  const std::uint64_t worker = Register();
  // No project: the poll waits, then answers with nothing.
  const auto start = std::chrono::steady_clock::now();
  v1::LeaseResponse leased;
  ASSERT_TRUE(Lease(worker, 1, 0.5, &leased).ok());
  EXPECT_EQ(leased.tasks_size(), 0);
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(400));
  // A project submitted while a poll waits is handed to it.
  std::thread submitter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    Submit(Spec(kSpec));
  });
  ASSERT_TRUE(Lease(worker, 3, 20.0, &leased).ok());
  submitter.join();
  EXPECT_EQ(leased.tasks_size(), 3);
}

TEST_F(RpcTest, WatchStreamsEveryGenerationUntilTheEnd) {
  const std::uint64_t id = Submit(Spec(kSpec));
  grpc::ClientContext context;
  v1::ProjectRequest request;
  request.set_project_id(id);
  auto reader = projects_->WatchProject(&context, request);
  v1::WatchEvent first;
  ASSERT_TRUE(reader->Read(&first));
  EXPECT_EQ(first.status().state(), v1::PROJECT_RUNNING);
  std::thread work([&] { Drain(Register()); });
  std::vector<std::uint32_t> generations;
  v1::WatchEvent event;
  v1::ProjectState last = v1::PROJECT_STATE_UNSPECIFIED;
  while (reader->Read(&event)) {
    for (const v1::GenerationStats& g : event.generations()) generations.push_back(g.generation());
    last = event.status().state();
  }
  work.join();
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_EQ(generations, (std::vector<std::uint32_t>{0, 1, 2}));
  EXPECT_EQ(last, v1::PROJECT_FINISHED);
}

// Issue 12's hostile worker, through the worker service: results for a task leased to someone
// else, from a worker id that never registered, or that no evaluation gives, are refused and
// never reach the results folder; the honest run is unchanged.
TEST_F(RpcTest, AHostileWorkerCannotPlantResults) {
  const std::uint64_t id = Submit(Spec(kSpec));
  const std::uint64_t honest = Register();
  const std::uint64_t hostile = Register();
  v1::LeaseResponse leased;
  ASSERT_TRUE(Lease(honest, 1, 0.0, &leased).ok());
  ASSERT_EQ(leased.tasks_size(), 1);
  const std::uint64_t task = leased.tasks(0).task_id();
  auto plant = [&](std::uint64_t worker, std::uint64_t task_id, double fitness, double wall) {
    v1::SubmitResultsRequest request;
    request.set_worker_id(worker);
    v1::TaskResult* r = request.add_results();
    r->set_task_id(task_id);
    r->mutable_result()->set_fitness(fitness);
    r->mutable_result()->set_parts(-100);
    r->set_wall_seconds(wall);
    grpc::ClientContext context;
    v1::SubmitResultsResponse response;
    EXPECT_TRUE(workers_->SubmitResults(&context, request, &response).ok());
    return response;
  };
  // Another worker's task, a queued one (the next ids), a worker that never registered.
  EXPECT_EQ(plant(hostile, task, 1e308, 0.1).refused(), 1u);
  EXPECT_EQ(plant(hostile, task + 1, 1e308, 0.1).refused(), 1u);
  EXPECT_EQ(plant(999999999, task, 1e308, 0.1).refused(), 1u);
  // Its own task, with a result no evaluation gives.
  v1::LeaseResponse own;
  ASSERT_TRUE(Lease(hostile, 1, 0.0, &own).ok());
  ASSERT_EQ(own.tasks_size(), 1);
  EXPECT_EQ(plant(hostile, own.tasks(0).task_id(), 1e308, 1e308).refused(), 1u);
  EXPECT_EQ(app_->scheduler().counters().refused, 4);
  // The honest worker runs the project; its folder is what `ero run` writes.
  EvaluateAndSubmit(honest, leased);
  Drain(honest);
  v1::ProjectStatus status;
  ASSERT_TRUE(Get(id, &status).ok());
  ASSERT_EQ(status.state(), v1::PROJECT_FINISHED);
  const std::string generations = Read(data_ / "projects" / "1" / "generations.csv");
  EXPECT_THAT(generations, Not(HasSubstr("e+308")));
  const std::string individuals = Read(data_ / "projects" / "1" / "individuals.csv");
  EXPECT_THAT(individuals, Not(HasSubstr("-100")));
}

// Issue 12: a results folder whose state database was deleted is listed as damaged (failed,
// with why) after a restart, not forgotten: its files download, and it can be removed.
TEST_F(RpcTest, AFolderWithoutItsStateDatabaseIsListedAsDamaged) {
  const std::uint64_t id = Submit(Spec(kSpec));
  Drain(Register());
  Restart([&] { ASSERT_TRUE(fs::remove(data_ / "state" / "1.db")); });
  v1::ProjectStatus status;
  ASSERT_TRUE(Get(id, &status).ok());
  EXPECT_EQ(status.state(), v1::PROJECT_FAILED);
  EXPECT_EQ(status.name(), "rpc");
  EXPECT_THAT(status.error(), HasSubstr("1.db) is missing"));
  grpc::Status downloaded;
  const std::map<std::string, std::string> files = Download(id, &downloaded);
  EXPECT_TRUE(downloaded.ok()) << downloaded.error_message();
  EXPECT_TRUE(files.count("generations.csv"));
  grpc::ClientContext context;
  v1::ProjectRequest request;
  request.set_project_id(id);
  v1::ProjectStatus removed;
  EXPECT_TRUE(projects_->RemoveProject(&context, request, &removed).ok());
  EXPECT_FALSE(fs::exists(data_ / "projects" / "1"));
}

TEST_F(RpcTest, NewIdsContinueAfterTheDataDirsLast) {
  Submit(Spec(kSpec));
  Submit(Spec(kSpec));
  Restart();
  EXPECT_EQ(Submit(Spec(kSpec)), 3u);
}

}  // namespace
}  // namespace ero
