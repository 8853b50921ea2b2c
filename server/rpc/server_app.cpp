#include "server/rpc/server_app.h"

#include <chrono>

#include <fmt/format.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/spdlog.h>

namespace ero {
namespace {

// The services the health service names besides the server as a whole ("").
constexpr const char* kHealthServices[] = {"ero.v1.ProjectService", "ero.v1.WorkerService"};

}  // namespace

StatusOr<std::unique_ptr<ServerApp>> ServerApp::Start(ServerOptions options) {
  std::unique_ptr<ServerApp> app(new ServerApp());
  StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      ServerCredentials(options.tls, options.plaintext);
  if (!credentials.ok()) return credentials.status();
  // The data dir, and every project on it going on from its last checkpoint.
  ERO_ASSIGN_OR_RETURN(app->core_, ServerCore::Open(options.data_dir, options.scheduler));
  app->project_service_ = std::make_unique<ProjectServiceImpl>(
      *app->core_, [] {
        return std::chrono::duration<double>(
                   std::chrono::system_clock::now().time_since_epoch())
            .count();
      },
      options.tokens);
  app->worker_service_ =
      std::make_unique<WorkerServiceImpl>(app->core_->scheduler(), options.scheduler, options.tokens);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, *credentials, &app->port_);
  builder.RegisterService(app->project_service_.get());
  builder.RegisterService(app->worker_service_.get());
  builder.SetMaxReceiveMessageSize(options.max_message_bytes);
  builder.SetMaxSendMessageSize(options.max_message_bytes);
  // Keepalive: find dead peers of long polls and streams; let workers ping while idle.
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, 20000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 10000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 5000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  // gRPC shares a port with any other server by default (SO_REUSEPORT), and calls would then
  // alternate between the two: an address in use is refused instead.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  app->server_ = builder.BuildAndStart();
  if (!app->server_ || app->port_ == 0) {
    return FailedPreconditionError(fmt::format(
        "--listen {}: cannot listen there (in use by another process, or not an address of "
        "this machine)",
        options.listen));
  }
  if (grpc::HealthCheckServiceInterface* health = app->server_->GetHealthCheckService()) {
    health->SetServingStatus(true);
    for (const char* service : kHealthServices) health->SetServingStatus(service, true);
  }
  if (Status started = app->StartSidePorts(options); !started.ok()) {
    app->server_->Shutdown();
    return started;
  }
  app->options_ = std::move(options);
  app->ticker_ = std::thread([raw = app.get()] { raw->TickLoop(); });
  return app;
}

Status ServerApp::StartSidePorts(const ServerOptions& options) {
  if (!options.http.empty()) {
    DashboardOptions dashboard;
    dashboard.listen = options.http;
    dashboard.token = options.tokens.client;
    dashboard.tls = {options.tls.cert, options.tls.key, ""};
    ResultsStore* results = &core_->store();
    StatusOr<std::unique_ptr<Dashboard>> started =
        Dashboard::Start(dashboard, core_->scheduler(),
                         [results](std::uint64_t id) { return results->FolderOf(id); });
    if (!started.ok()) return started.status();
    dashboard_ = *std::move(started);
  }
  if (!options.health_listen.empty()) {
    StatusOr<std::unique_ptr<HealthPort>> health = HealthPort::Start(options.health_listen);
    if (!health.ok()) {
      if (dashboard_) dashboard_->Stop();
      return health.status();
    }
    health_ = *std::move(health);
    health_->SetServing(true);
  }
  if (!options.metrics.empty()) {
    StatusOr<std::unique_ptr<MetricsExporter>> metrics =
        MetricsExporter::Start(options.metrics, core_->scheduler());
    if (!metrics.ok()) {
      if (health_) health_->Shutdown();
      if (dashboard_) dashboard_->Stop();
      return metrics.status();
    }
    metrics_ = *std::move(metrics);
  }
  return Status::Ok();
}

ServerApp::~ServerApp() { Shutdown(); }

std::string ServerApp::address() const {
  const std::string& listen = options_.listen;
  const std::size_t colon = listen.rfind(':');
  return fmt::format("{}:{}", colon == std::string::npos ? listen : listen.substr(0, colon), port_);
}

std::string ServerApp::dashboard_url() const { return dashboard_ ? dashboard_->url() : ""; }

void ServerApp::TickLoop() {
  long expired = 0;
  long failed = 0;
  long suspects = 0;
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    stop_.wait_for(lock, std::chrono::duration<double>(options_.tick_seconds));
    if (stopping_) break;
    lock.unlock();
    core_->scheduler().Tick();
    const Scheduler::Counters counters = core_->scheduler().counters();
    if (counters.expired > expired) {
      spdlog::warn("{} leases expired: their tasks are queued again", counters.expired - expired);
      expired = counters.expired;
    }
    if (counters.suspects > suspects) {
      spdlog::info(
          "{} tasks were lost together by workers that held several: none is charged an "
          "attempt; each is evaluated alone from now on",
          counters.suspects - suspects);
      suspects = counters.suspects;
    }
    if (counters.failed > failed) {
      spdlog::error("{} tasks given up: every attempt was lost (recorded as failed with fitness "
                    "0; `ero status` counts them)",
                    counters.failed - failed);
      failed = counters.failed;
    }
    lock.lock();
  }
}

void ServerApp::Shutdown(double grace_seconds) {
  {
    std::unique_lock lock(mutex_);
    if (stopped_) {
      // Another caller is stopping the server: cut its drain short and wait for it to end.
      cut_drain_ = true;
      stop_.notify_all();
      stop_.wait(lock, [this] { return done_; });
      return;
    }
    stopped_ = true;
  }
  // First of all, the health service says the server is going; through the drain it serves on
  // as before, ticks included.
  if (server_) {
    if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService()) {
      health->SetServingStatus(false);
      for (const char* service : kHealthServices) health->SetServingStatus(service, false);
    }
  }
  if (health_) health_->SetServing(false);
  if (options_.drain_seconds > 0) {
    spdlog::info("health NOT_SERVING; stopping in {:g} s", options_.drain_seconds);
    std::unique_lock lock(mutex_);
    stop_.wait_for(lock, std::chrono::duration<double>(options_.drain_seconds),
                   [this] { return cut_drain_; });
  }
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  stop_.notify_all();
  if (ticker_.joinable()) ticker_.join();
  if (dashboard_) dashboard_->Stop();
  metrics_.reset();
  if (core_) core_->scheduler().Shutdown();
  if (server_) {
    server_->Shutdown(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(static_cast<long>(grace_seconds * 1000)));
  }
  // No result can come in any more: what the generations in progress have goes to disk.
  if (core_) core_->scheduler().SaveProgress();
  if (health_) health_->Shutdown();
  {
    std::lock_guard lock(mutex_);
    done_ = true;
  }
  stop_.notify_all();
}

void ServerApp::Wait() {
  std::unique_lock lock(mutex_);
  stop_.wait(lock, [this] { return stopped_; });
  lock.unlock();
  if (server_) server_->Wait();
}

}  // namespace ero
