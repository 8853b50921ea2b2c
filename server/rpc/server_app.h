// ero-server in one object: the scheduler, the results store, both gRPC services, the health
// service, keepalive and message limits configured in one place, and the thread that makes
// time pass for the scheduler. `ero-server`'s main and the tests start it the same way.
#pragma once

#include <grpcpp/grpcpp.h>

#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "common/rpc/auth.h"
#include "common/rpc/task_codec.h"
#include "common/status/status.h"
#include "server/core/server_core.h"
#include "server/http/dashboard.h"
#include "server/rpc/health_port.h"
#include "server/metrics/metrics.h"
#include "server/rpc/project_service.h"
#include "server/rpc/worker_service.h"
#include "server/scheduler/scheduler.h"

namespace ero {

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";  // loopback unless asked otherwise; port 0 picks one
  std::filesystem::path data_dir = "ero-data";
  Scheduler::Options scheduler;
  double tick_seconds = 0.1;               // how often leases and long polls are checked
  Tokens tokens;                           // empty: that service is open
  TlsFiles tls;                            // cert and key: TLS (ca: client certificates required)
  bool plaintext = true;                   // no TLS; ero-server asks for it off loopback
  int max_message_bytes = kMaxMessageBytes;
  // The live dashboard's host:port (http/dashboard.h); empty: none. It takes the client token
  // and the TLS certificate and key of the gRPC side.
  std::string http;
  // Seconds between the start of a shutdown and the port closing: the health service answers
  // NOT_SERVING from the start, so probes and load balancers see the server going (docs/deploy.md).
  double drain_seconds = 0.0;
  // Prometheus metrics at http://METRICS/metrics (metrics/metrics.h); empty: none.
  std::string metrics;
  // A plaintext port with nothing but the health service (health_port.h); empty: none.
  std::string health_listen;
};

class ServerApp {
 public:
  // Binds and starts serving. FailedPrecondition when the address cannot be bound or the data
  // dir cannot be used.
  static StatusOr<std::unique_ptr<ServerApp>> Start(ServerOptions options);
  ~ServerApp();

  // The port it listens on (the chosen one for port 0).
  int port() const { return port_; }
  std::string address() const;
  Scheduler& scheduler() { return core_->scheduler(); }
  // The dashboard's address (http(s)://host:port/), empty without --http.
  std::string dashboard_url() const;
  Dashboard* dashboard() { return dashboard_.get(); }
  // http://host:port/metrics, empty without --metrics.
  std::string metrics_url() const { return metrics_ ? metrics_->url() : ""; }
  // The health port's port, 0 without --health-listen.
  int health_port() const { return health_ ? health_->port() : 0; }

  // Health NOT_SERVING at once, serving on for the options' drain_seconds; then answers waiting
  // long polls, ends streams, stops within `grace_seconds`. A second call cuts the drain short
  // and returns once the first has ended.
  void Shutdown(double grace_seconds = 5.0);
  // Blocks until Shutdown() (from another thread or a signal handler's helper thread).
  void Wait();

 private:
  ServerApp() = default;
  // The dashboard, the health port and the metrics, those the options ask for; on an error,
  // those started are stopped again.
  Status StartSidePorts(const ServerOptions& options);
  void TickLoop();

  ServerOptions options_;
  std::unique_ptr<ServerCore> core_;
  std::unique_ptr<ProjectServiceImpl> project_service_;
  std::unique_ptr<Dashboard> dashboard_;
  std::unique_ptr<MetricsExporter> metrics_;  // reads core_'s scheduler: declared after it
  std::unique_ptr<WorkerServiceImpl> worker_service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<HealthPort> health_;
  int port_ = 0;
  std::thread ticker_;
  std::mutex mutex_;
  std::condition_variable stop_;
  bool stopping_ = false;
  bool stopped_ = false;    // a Shutdown() has begun
  bool cut_drain_ = false;  // a second Shutdown() came during the drain
  bool done_ = false;       // the first Shutdown() has ended
};

}  // namespace ero
