// ero-worker --server ADDR [--threads N]: evaluates tasks for an ero-server; keeps no state.
#include <atomic>
#include <csignal>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "concurrency/thread_pool.h"
#include "remote/remote_worker.h"

int main(int argc, char** argv) {
  CLI::App app{"ero-worker: evaluates creatures for an ero-server"};
  ero::RemoteWorkerOptions options;
  options.threads = ero::ThreadPool::HardwareThreads();
  app.add_option("--server", options.server, "The server's address (host:port)")
      ->envname("ERO_SERVER")
      ->capture_default_str();
  app.add_option("--threads", options.threads, "Simulation threads (default: one per core)")
      ->check(CLI::Range(1, 4096));
  app.add_option("--name", options.name, "Name shown by `ero workers`");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::atomic<bool> stop{false};
  std::thread stopper([&] {
    int signal = 0;
    sigwait(&signals, &signal);
    if (!stop.exchange(true)) {
      spdlog::info("signal {}: finishing the tasks in hand", signal);
    }
  });
  const int rc = ero::RunRemoteWorker(options, stop);
  if (!stop.exchange(true)) pthread_kill(stopper.native_handle(), SIGTERM);
  stopper.join();
  return rc;
}
