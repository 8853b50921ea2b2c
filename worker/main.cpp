// ero-worker --server ADDR [--threads N]: evaluates tasks for an ero-server; keeps no state.
// SIGTERM or SIGINT: no more leases; the tasks in hand are finished and sent; those still
// running after 30 s are given back to the server.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <iostream>
#include <thread>

#include "common/cli/exit_codes.h"
#include "common/cli/logging.h"
#include "common/rpc/locks.h"
#include "common/concurrency/thread_pool.h"
#include "common/rpc/auth.h"
#include "common/rpc/version.h"
#include "worker/remote/remote_worker.h"

int main(int argc, char** argv) {
  ero::UseReleaseLockChecks();
  CLI::App app{"ero-worker: evaluates creatures for an ero-server"};
  app.set_version_flag("--version", ero::VersionLine("ero-worker"), "Print the version and exit");
  ero::RemoteWorkerOptions options;
  options.threads = ero::ThreadPool::HardwareThreads();
  app.add_option("--server", options.server, "The server's address (host:port)")
      ->envname("ERO_SERVER")
      ->capture_default_str();
  app.add_option("--threads", options.threads,
                 "Simulation threads (or ERO_THREADS; default: one per core this process may "
                 "use: its CPU set and its container's CPU limit)")
      ->envname("ERO_THREADS")
      ->check(CLI::Range(1, 4096));
  app.add_option("--name", options.name, "Name shown by `ero workers`");
  app.add_option("--stop-grace", options.stop_grace_seconds,
                 "Seconds after SIGTERM before tasks still running are given back")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  std::string token_file;
  ero::TlsFiles tls;
  bool use_tls = false;
  app.add_option("--token-file", token_file, "File with the server's worker token (or ERO_WORKER_TOKEN)");
  app.add_flag("--tls", use_tls, "Connect with TLS, trusting the system's CAs");
  app.add_option("--tls-ca", tls.ca, "Connect with TLS, trusting this CA (PEM)");
  app.add_option("--tls-cert", tls.cert, "Worker certificate for mutual TLS (PEM)");
  app.add_option("--tls-key", tls.key, "Worker key for mutual TLS (PEM)");
  std::string log_format = "text";
  std::string log_level = "info";
  app.add_option("--log-format", log_format, "Log lines as text or json (one object per line)");
  app.add_option("--log-level", log_level,
                 "Least severe log level shown: trace, debug, info, warn, error, critical, off");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the help, the version or what was wrong; a wrong or missing argument is a
    // usage error, exit 1 (README, "Exit codes"), whatever CLI11's own code.
    return app.exit(e) == 0 ? ero::exit_code::kOk : ero::exit_code::kUsage;
  }
  if (const ero::Status logging = ero::ConfigureLogging("ero-worker", log_format, log_level);
      !logging.ok()) {
    std::cerr << "error: " << logging.message() << "\n";
    return ero::exit_code::kUsage;
  }
  // Before gRPC starts any thread, so that every thread inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  const auto connection = ero::ConnectionFrom(token_file, "ERO_WORKER_TOKEN", tls, use_tls);
  if (!connection.ok()) {
    std::cerr << "error: " << connection.status().message() << "\n";
    return ero::exit_code::OfInput(connection.status());
  }
  options.token = connection->token;
  options.credentials = connection->credentials;
  std::atomic<bool> stop{false};
  std::thread stopper([&] {
    int signal = 0;
    sigwait(&signals, &signal);
    if (!stop.exchange(true)) {
      spdlog::info("signal {}: finishing the tasks in hand (at most {:g} s)", signal,
                   options.stop_grace_seconds);
    }
  });
  const int rc = ero::RunRemoteWorker(options, stop);
  if (!stop.exchange(true)) pthread_kill(stopper.native_handle(), SIGTERM);
  stopper.join();
  return rc;
}
