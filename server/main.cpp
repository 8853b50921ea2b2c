// ero-server [--listen ADDR] [--data-dir DIR] ...: the coordinating server (thesis 2.3).
// docs/distributed.md, docs/reliability.md.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include "common/cli/exit_codes.h"
#include "common/cli/logging.h"
#include "common/rpc/locks.h"
#include "common/rpc/version.h"
#include "server/rpc/server_app.h"

int main(int argc, char** argv) {
  ero::UseReleaseLockChecks();
  CLI::App app{"ero-server: runs projects and hands their evaluations to ero-worker processes"};
  app.set_version_flag("--version", ero::VersionLine("ero-server"), "Print the version and exit");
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
  app.add_option("--max-attempts", options.scheduler.max_attempts,
                 "Attempts before a task whose evaluations keep failing is recorded as failed "
                 "(0: never give up)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  app.add_option("--task-timeout", options.scheduler.task_timeout,
                 "Seconds after which a leased task is taken back even with heartbeats (0: never)")
      ->check(CLI::Range(0.0, 1e7))
      ->capture_default_str();
  bool no_backups = false;
  app.add_flag("--no-backups", no_backups,
               "Never give idle workers copies of straggling tasks at generation ends");
  bool whole_generations = false;
  app.add_flag("--whole-generations", whole_generations,
               "Queue each generation once it is made whole, not child by child as it is made "
               "(the same results; for comparisons, docs/performance.md)");
  bool no_taper = false;
  app.add_flag("--no-prefetch-taper", no_taper,
               "Fill every worker's ready places whatever is left of a generation (the same "
               "results; for comparisons, docs/performance.md)");
  bool no_hand_over = false;
  app.add_flag("--no-hand-over", no_hand_over,
               "Never give an idle worker a task waiting on another at a generation's end (the "
               "same results; for comparisons, docs/performance.md)");
  bool no_idle_first = false;
  app.add_flag("--no-idle-first", no_idle_first,
               "While a generation streams, answer a worker with idle threads only with all it "
               "has room for, as others (the same results; for comparisons, docs/performance.md)");
  bool verify = false;
  app.add_flag("--verify-results", verify,
               "Untrusted pools: every task evaluated by two different workers and taken only "
               "when both agree (needs two workers; docs/reliability.md)");
  std::string client_token_file, worker_token_file;
  app.add_option("--client-token-file", client_token_file,
                 "File with the token clients must send (or ERO_CLIENT_TOKEN)");
  app.add_option("--worker-token-file", worker_token_file,
                 "File with the token workers must send (or ERO_WORKER_TOKEN)");
  app.add_option("--tls-cert", options.tls.cert, "TLS certificate chain (PEM)");
  app.add_option("--tls-key", options.tls.key, "TLS private key (PEM)");
  app.add_option("--tls-ca", options.tls.ca, "CA of client certificates; makes them required");
  app.add_option("--http", options.http,
                 "Serve the live dashboard on host:port (loopback unless named; docs/dashboard.md)");
  app.add_option("--metrics", options.metrics,
                 "Serve Prometheus metrics at http://host:port/metrics (no token: bind it to an "
                 "address only the monitoring reaches; docs/deploy.md)");
  app.add_option("--health-listen", options.health_listen,
                 "Also serve the gRPC health service alone, in plaintext, on host:port (for "
                 "probes that cannot speak TLS, such as Kubernetes')");
  app.add_option("--drain-seconds", options.drain_seconds,
                 "Seconds between SIGTERM and the port closing, the health service answering "
                 "NOT_SERVING meanwhile")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  bool plaintext = false;
  app.add_flag("--plaintext", plaintext,
               "Serve without TLS on an address other than loopback (a trusted network only)");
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
  if (const ero::Status logging = ero::ConfigureLogging("ero-server", log_format, log_level);
      !logging.ok()) {
    std::cerr << "error: " << logging.message() << "\n";
    return ero::exit_code::kUsage;
  }
  options.data_dir = data_dir;
  options.scheduler.backups = !no_backups;
  options.scheduler.stream_generations = !whole_generations;
  options.scheduler.taper_prefetch = !no_taper;
  options.scheduler.hand_over = !no_hand_over;
  options.scheduler.idle_first = !no_idle_first;
  options.scheduler.verify = verify;
  const auto client_token = ero::ReadToken(client_token_file, "ERO_CLIENT_TOKEN");
  const auto worker_token = ero::ReadToken(worker_token_file, "ERO_WORKER_TOKEN");
  for (const auto* token : {&client_token, &worker_token}) {
    if (!token->ok()) {
      std::cerr << "error: " << token->status().message() << "\n";
      return ero::exit_code::kBadInput;
    }
  }
  options.tokens = ero::Tokens{*client_token, *worker_token};
  if (!options.tokens.client.empty() && options.tokens.client == options.tokens.worker) {
    std::cerr << "error: the client and worker tokens must differ\n";
    return ero::exit_code::kUsage;
  }
  const bool tls = !options.tls.cert.empty() || !options.tls.key.empty();
  if (!tls && !options.tls.ca.empty()) {
    std::cerr << "error: --tls-ca (client certificates) needs --tls-cert and --tls-key\n";
    return ero::exit_code::kUsage;
  }
  if (tls && plaintext) {
    std::cerr << "error: --plaintext and --tls-cert/--tls-key exclude each other\n";
    return ero::exit_code::kUsage;
  }
  if (!tls && !plaintext && !ero::IsLoopback(options.listen)) {
    std::cerr << "error: --listen " << options.listen
              << " is reachable from other machines: give --tls-cert and --tls-key, or "
                 "--plaintext on a trusted network\n";
    return ero::exit_code::kUsage;
  }
  if (!options.http.empty() && !tls && !plaintext && !ero::IsLoopback(options.http)) {
    std::cerr << "error: --http " << options.http
              << " is reachable from other machines: give --tls-cert and --tls-key (the "
                 "dashboard is then HTTPS), or --plaintext on a trusted network\n";
    return ero::exit_code::kUsage;
  }
  options.plaintext = !tls;
  if (options.scheduler.heartbeat_seconds >= options.scheduler.lease_seconds) {
    std::cerr << "error: --heartbeat-seconds must be shorter than --lease-seconds\n";
    return ero::exit_code::kUsage;
  }

  // SIGINT and SIGTERM go to one thread that stops the server.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  ero::StatusOr<std::unique_ptr<ero::ServerApp>> server = ero::ServerApp::Start(options);
  if (!server.ok()) {
    // A port or data dir in use, or one that cannot be made: cannot start; an unreadable TLS
    // file: bad input.
    std::cerr << "error: " << server.status().message() << "\n";
    const std::string m = server.status().message();
    const bool in_use = m.rfind("--data-dir", 0) == 0 || m.rfind("--listen", 0) == 0 ||
                        m.rfind("--http: cannot listen", 0) == 0 || m.rfind("--metrics", 0) == 0 ||
                        m.rfind("--health-listen", 0) == 0;
    return in_use ? ero::exit_code::kCannotStart : ero::exit_code::OfInput(server.status());
  }
  spdlog::info("ero-server listening on {} ({}{}), data in {}", (*server)->address(),
               tls ? "TLS" : "plaintext",
               options.tokens.client.empty() && options.tokens.worker.empty() ? ", no tokens"
                                                                              : ", tokens required",
               data_dir);
  if (!(*server)->dashboard_url().empty()) {
    spdlog::info("dashboard at {}", (*server)->dashboard_url());
  }
  if ((*server)->health_port() != 0) {
    spdlog::info("health service alone on port {} (plaintext)", (*server)->health_port());
  }
  if (!(*server)->metrics_url().empty()) {
    spdlog::info("metrics at {}", (*server)->metrics_url());
  }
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
  return ero::exit_code::kOk;
}
