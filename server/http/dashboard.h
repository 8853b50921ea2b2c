// The live dashboard over HTTP (docs/dashboard.md): `ero-server --http ADDR` and
// `ero run --http ADDR` serve it from their scheduler. A page (GET /) with the projects,
// the workers and, per project, the fitness, speciation, efficiency and coverage graphs and
// final positions, updated by server-sent events as generations finish; and JSON endpoints
// under /api/ that the page reads. Read-only: nothing here changes a project.
//
// Security as the gRPC side: loopback unless asked otherwise, the client token required of
// every request when the server has one (an `Authorization: Bearer` header, or `?token=` for a
// browser), HTTPS with the server's certificate and key when it has them.
//
// Thread-safe; the HTTP server runs on threads of its own until Stop() or destruction.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <tuple>

#include "common/rpc/auth.h"
#include "common/status/status.h"
#include "server/scheduler/scheduler.h"

namespace httplib {
class Server;
}

namespace ero {

struct DashboardOptions {
  std::string listen = "127.0.0.1:8080";  // host:port; port 0 picks a free one
  std::string token;                       // required of every request when set
  TlsFiles tls;                            // cert and key: HTTPS with them
  double poll_seconds = 0.2;               // how often the event stream looks for changes
  int replay_cache = 32;                   // replays kept for the next viewer
};

class Dashboard {
 public:
  // A project's results folder (the CSV files the graphs are drawn from).
  using FolderOf = std::function<std::filesystem::path(std::uint64_t project)>;

  // Binds and starts serving. InvalidArgument for an address that is not host:port,
  // FailedPrecondition when it cannot be bound or a TLS file cannot be used.
  static StatusOr<std::unique_ptr<Dashboard>> Start(DashboardOptions options,
                                                    Scheduler& scheduler, FolderOf folder_of);
  ~Dashboard();
  Dashboard(const Dashboard&) = delete;
  Dashboard& operator=(const Dashboard&) = delete;

  int port() const { return port_; }
  // http(s)://host:port/
  std::string url() const;
  // Ends the event streams and stops serving (waits for the server's threads).
  void Stop();
  // Clients connected to the event stream now, and long polls waiting now.
  int event_streams() const { return streams_; }
  int waiting() const { return waits_; }

 private:
  Dashboard(DashboardOptions options, Scheduler& scheduler, FolderOf folder_of);
  void Routes();
  // One JSON line of every project's status, and a signature that changes when any of them
  // does (state, generation, tasks done).
  std::string ProjectsJson(std::string* signature) const;
  // The compatibility map of the project's population now (CompatibilityJson), computed once
  // per generation; empty while a generation is being finished.
  std::string CompatibilityOf(std::uint64_t project);
  // The viewer's data (web::ReplayData) of generation `generation`'s best individual tested
  // in environment `environment`, once a worker has recorded it: asked of the scheduler the
  // first time, shared by every request for it while it is recorded, kept for the next ones.
  using ReplayKey = std::tuple<std::uint64_t, int, int>;
  StatusOr<std::shared_future<StatusOr<std::string>>> Replay(std::uint64_t project,
                                                             int generation, int environment);

  DashboardOptions options_;
  Scheduler& scheduler_;
  FolderOf folder_of_;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  std::string host_;
  int port_ = 0;
  bool https_ = false;
  std::atomic<bool> stopping_{false};
  std::atomic<int> streams_{0};
  std::atomic<int> waits_{0};
  // The last compatibility map drawn per project: (generation, CompatibilityJson).
  std::mutex compatibility_mutex_;
  std::map<std::uint64_t, std::pair<int, std::string>> compatibility_;
  std::mutex replays_mutex_;
  std::map<ReplayKey, std::shared_future<StatusOr<std::string>>> replays_;
  std::deque<ReplayKey> replay_order_;  // oldest first, for the cache's bound
};

}  // namespace ero
