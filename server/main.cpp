// ero-server [--listen ADDR] [--data-dir DIR]: the coordinating server (thesis 2.3).
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "rpc/server_app.h"

int main(int argc, char** argv) {
  CLI::App app{"ero-server: runs projects and hands their evaluations to ero-worker processes"};
  ero::ServerOptions options;
  std::string data_dir = options.data_dir.string();
  app.add_option("--listen", options.listen, "Address to listen on (host:port)")
      ->capture_default_str();
  app.add_option("--data-dir", data_dir, "Folder for the projects' results")->capture_default_str();
  app.add_option("--lease-seconds", options.scheduler.lease_seconds,
                 "How long a task stays with a silent worker")
      ->check(CLI::Range(1.0, 86400.0))
      ->capture_default_str();
  app.add_option("--heartbeat-seconds", options.scheduler.heartbeat_seconds,
                 "How often workers report")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  options.data_dir = data_dir;
  if (options.scheduler.heartbeat_seconds >= options.scheduler.lease_seconds) {
    std::cerr << "error: --heartbeat-seconds must be shorter than --lease-seconds\n";
    return 1;
  }

  // SIGINT and SIGTERM go to one thread that stops the server.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  ero::StatusOr<std::unique_ptr<ero::ServerApp>> server = ero::ServerApp::Start(options);
  if (!server.ok()) {
    std::cerr << "error: " << server.status().message() << "\n";
    return 1;
  }
  spdlog::info("ero-server listening on {}, data in {}", (*server)->address(), data_dir);
  std::thread stopper([&] {
    int signal = 0;
    sigwait(&signals, &signal);
    spdlog::info("signal {}: shutting down", signal);
    (*server)->Shutdown();
  });
  (*server)->Wait();
  // A shutdown not made by a signal (none today) would leave the stopper waiting.
  pthread_kill(stopper.native_handle(), SIGTERM);
  stopper.join();
  spdlog::info("ero-server stopped");
  return 0;
}
