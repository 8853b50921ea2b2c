// ero: the command-line client. Parses flags and hands them to the commands in commands/.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <iostream>

#include "client/commands/experiment_command.h"
#include "client/commands/interrupt.h"
#include "client/commands/remote_commands.h"
#include "client/commands/report_command.h"
#include "client/commands/run_command.h"
#include "client/commands/simulate_command.h"
#include "client/commands/view_command.h"
#include "common/cli/exit_codes.h"
#include "common/rpc/locks.h"
#include "common/rpc/auth.h"
#include "common/rpc/version.h"

int main(int argc, char** argv) {
  ero::UseReleaseLockChecks();
  // The commands print their own lines; the libraries' logs only say what went wrong.
  spdlog::set_level(spdlog::level::warn);
  CLI::App app{"ero: evolve the bodies and brains of virtual creatures"};
  app.set_version_flag("--version", ero::VersionLine("ero"), "Print the version and exit");
  app.require_subcommand(1);

  ero::RunArgs run;
  CLI::App* run_cmd = app.add_subcommand("run", "Run a whole project on this machine");
  run_cmd->add_option("spec", run.spec_path, "Project spec (text format or JSON)")->required();
  run_cmd->add_option("--threads", run.threads, "Simulation threads (default: one per core)");
  run_cmd->add_option("--generations", run.overrides.generations, "Override the spec's generations");
  run_cmd->add_option("--population", run.overrides.population, "Override the spec's population size");
  run_cmd->add_option("--seed", run.overrides.seed, "Override the spec's seed");
  run_cmd->add_option("--algorithm", run.overrides.algorithm, "Override the algorithm: neat, ga (from random creatures, as Sims) or random");
  run_cmd->add_option("--out", run.out, "Results folder (default: results/<name>)");
  run_cmd->add_flag("--overwrite", run.overwrite, "Replace a run already in the results folder");
  run_cmd->add_flag("--resume", run.resume,
                    "Go on with the unfinished run in the results folder (also done without it)");
  run_cmd->add_flag("--quiet", run.quiet, "No progress lines");
  run_cmd->add_option("--http", run.http,
                      "Serve the live dashboard on host:port while it runs (docs/dashboard.md)");

  ero::ViewArgs view;
  CLI::App* view_cmd = app.add_subcommand(
      "view", "Simulate a creature and write a page that plays it in 3D (docs/replay.md)");
  view_cmd->add_option("genome", view.genome_path,
                       "A genome file, or an individual a run recorded (JSON)")->required();
  view_cmd->add_option("--project", view.evaluation.project,
                       "A run's results folder or a spec: its own evaluation and seed");
  view_cmd->add_option("--env", view.evaluation.environment,
                       "Environment: water, sea-floor, low-viscosity, barrier");
  view_cmd->add_option("--seconds", view.evaluation.seconds, "Simulated seconds (default 60)");
  view_cmd->add_option("--fitness", view.evaluation.fitness,
                       "Fitness measure: distance, speed or target");
  view_cmd->add_option("--seed", view.seed, "Evaluation seed (default: the recorded one, else 0)");
  view_cmd->add_option("-o,--output", view.output, "The page (default: the file's stem + .html)");
  view_cmd->add_option("--replay", view.replay_path,
                       "Also write the replay itself: .json as JSON, else binary");
  view_cmd->add_option("--frame-steps", view.steps_per_frame,
                       "A frame every this many steps (default 2: 30 frames a second)");

  ero::ReportArgs report;
  CLI::App* report_cmd = app.add_subcommand(
      "report", "Write one HTML file with a run's graphs and replays (docs/report.md)");
  report_cmd->add_option("results", report.results_dir, "A run's results folder")->required();
  report_cmd->add_option("-o,--output", report.output, "The report (default RESULTS/report.html)");
  report_cmd->add_option("--replays", report.replays,
                         "Replay the bests of this many generations: the best found, the last "
                         "and evenly spaced others")
      ->capture_default_str();
  report_cmd->add_option("--generations", report.generations,
                         "Replay the bests of exactly these generations instead")
      ->delimiter(',')
      ->allow_extra_args(false);
  report_cmd->add_option("--frame-steps", report.steps_per_frame,
                         "A replay frame every this many steps")
      ->capture_default_str();

  ero::SimulateArgs simulate;
  CLI::App* sim = app.add_subcommand("simulate", "Evaluate saved genomes and print their fitness");
  sim->add_option("genome", simulate.genome_paths,
                  "Genome files, or individuals a run recorded (JSON)")->required();
  sim->add_option("--project", simulate.project,
                  "A run's results folder or a spec: evaluate with its settings");
  sim->add_option("--env", simulate.environment,
                  "Environment: water, sea-floor, low-viscosity, barrier");
  sim->add_option("--seconds", simulate.seconds, "Simulated seconds (default 60)");
  sim->add_option("--fitness", simulate.fitness, "Fitness measure: distance, speed or target");
  sim->add_option("--seed", simulate.seed, "Evaluation seed (default: the recorded one, else 0)");
  sim->add_flag("--json", simulate.json, "Print each result as one line of JSON");
  sim->add_flag("--check", simulate.check,
                "The integration check: fitness at several ODE steps per step and physics seeds");
  sim->add_option("--check-substeps", simulate.check_substeps,
                  "ODE steps per step the check tests (default 1,2,4,16)")
      ->delimiter(',');
  sim->add_option("--check-seeds", simulate.check_seeds,
                  "Physics seeds the check tests at each, the creature's own first (default 10)");
  sim->add_option("--threads", simulate.threads, "Threads for --check (default: every core)");
  sim->add_option("--trajectory", simulate.trajectory_path,
                  "Write every part's pose at every step to this CSV file (one genome only)");

  ero::ExperimentArgs experiment;
  CLI::App* exp = app.add_subcommand(
      "experiment", "Run specs over several seeds and summarise them with t-tests");
  exp->add_option("spec", experiment.spec_paths, "Project specs")->required();
  exp->add_option("--seeds", experiment.seeds, "Seeds per configuration (1..N)")
      ->capture_default_str();
  exp->add_option("--algorithms", experiment.algorithms,
                  "Run every spec under each of these: neat, ga (from random creatures, as Sims), random")
      ->delimiter(',')
      ->allow_extra_args(false);
  exp->add_option("--population", experiment.population, "Override the population size");
  exp->add_option("--generations", experiment.generations, "Override the generations");
  exp->add_option("--seconds", experiment.seconds, "Override the evaluation's seconds");
  exp->add_option("--target", experiment.target,
                  "Report the generation each run first reaches this fitness");
  exp->add_option("--cross-environments", experiment.cross_environments,
                  "Also test every generation's best in each of these environments and compare "
                  "the minimum (3.4's baselines)")
      ->delimiter(',')
      ->allow_extra_args(false);
  exp->add_option("--threads", experiment.threads, "Simulation threads (default: one per core)");
  exp->add_option("--parallel", experiment.parallel,
                  "Runs side by side, sharing the threads (default 1; the results are the same)");
  exp->add_option("--out", experiment.out, "Folder for the runs and the summary")
      ->capture_default_str();
  exp->add_flag("--overwrite", experiment.overwrite, "Replace runs already in the folder");

  // The server's commands. --server may come before or after the subcommand.
  ero::RemoteArgs remote;
  app.fallthrough();
  app.add_option("--server", remote.server, "ero-server address (host:port)")
      ->envname("ERO_SERVER")
      ->capture_default_str();
  std::string token_file;
  ero::TlsFiles tls;
  bool use_tls = false;
  app.add_option("--token-file", token_file, "File with the server's client token (or ERO_TOKEN)");
  app.add_flag("--tls", use_tls, "Connect with TLS, trusting the system's CAs");
  app.add_option("--tls-ca", tls.ca, "Connect with TLS, trusting this CA (PEM)");
  app.add_option("--tls-cert", tls.cert, "Client certificate for mutual TLS (PEM)");
  app.add_option("--tls-key", tls.key, "Client key for mutual TLS (PEM)");
  std::string spec_path;
  ero::SpecOverrides submit_overrides;
  CLI::App* submit = app.add_subcommand("submit", "Submit a project to the server; prints its id");
  submit->add_option("spec", spec_path, "Project spec (text format or JSON)")->required();
  submit->add_option("--generations", submit_overrides.generations, "Override the spec's generations");
  submit->add_option("--population", submit_overrides.population, "Override the spec's population size");
  submit->add_option("--seed", submit_overrides.seed, "Override the spec's seed");
  submit->add_option("--algorithm", submit_overrides.algorithm,
                     "Override the algorithm: neat, ga (from random creatures, as Sims) or random");
  CLI::App* list = app.add_subcommand("list", "List the server's projects");
  list->add_flag("--json", remote.json, "Print JSON");
  std::uint64_t project = 0;
  CLI::App* status = app.add_subcommand("status", "Show one project's state");
  status->add_option("id", project, "Project id")->required();
  status->add_flag("--json", remote.json, "Print JSON");
  CLI::App* watch = app.add_subcommand("watch", "Follow a project live until it ends (Ctrl-C stops)");
  watch->add_option("id", project, "Project id")->required();
  std::vector<std::pair<std::string, CLI::App*>> actions;
  for (const char* action : {"pause", "resume", "remove"}) {
    CLI::App* a = app.add_subcommand(action, std::string(action) + " a project");
    a->add_option("id", project, "Project id")->required();
    actions.emplace_back(action, a);
  }
  std::string download_dir;
  bool download_overwrite = false;
  CLI::App* download = app.add_subcommand("download", "Download a project's results folder");
  download->add_option("id", project, "Project id")->required();
  download->add_option("-o,--out", download_dir, "Folder to write")->required();
  download->add_flag("--overwrite", download_overwrite, "Replace files already in the folder");
  CLI::App* workers = app.add_subcommand("workers", "List the workers connected to the server");
  workers->add_flag("--json", remote.json, "Print JSON");
  CLI::App* stats = app.add_subcommand(
      "stats", "A project's tasks in flight over time (the efficiency graph), as CSV");
  stats->add_option("id", project, "Project id")->required();
  stats->add_flag("--json", remote.json, "Print JSON: generations and activity");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the help, the version or what was wrong; a wrong or missing argument is a
    // usage error, exit 1 (README, "Exit codes"), whatever CLI11's own code.
    return app.exit(e) == 0 ? ero::exit_code::kOk : ero::exit_code::kUsage;
  }
  if (run_cmd->parsed()) {
    run.tty = isatty(STDOUT_FILENO) != 0;
    run.interrupted = ero::CatchInterrupts();
    return ero::RunProject(run, std::cout, std::cerr);
  }
  if (!sim->parsed() && !exp->parsed()) {  // a server command
    const auto connection = ero::ConnectionFrom(token_file, "ERO_TOKEN", tls, use_tls);
    if (!connection.ok()) {
      std::cerr << "error: " << connection.status().message() << "\n";
      return ero::exit_code::OfInput(connection.status());
    }
    remote.token = connection->token;
    remote.credentials = connection->credentials;
  }
  if (report_cmd->parsed()) return ero::RunReport(report, std::cout, std::cerr);
  if (view_cmd->parsed()) return ero::RunView(view, std::cout, std::cerr);
  if (sim->parsed()) return ero::RunSimulate(simulate, std::cout, std::cerr);
  if (exp->parsed()) {
    experiment.interrupted = ero::CatchInterrupts();
    return ero::RunExperiment(experiment, std::cout, std::cerr);
  }
  if (submit->parsed()) {
    return ero::RunSubmit(remote, spec_path, submit_overrides, std::cout, std::cerr);
  }
  if (list->parsed()) return ero::RunList(remote, std::cout, std::cerr);
  if (status->parsed()) return ero::RunStatus(remote, project, std::cout, std::cerr);
  if (watch->parsed()) {
    remote.tty = isatty(STDOUT_FILENO) != 0;
    return ero::RunWatch(remote, project, std::cout, std::cerr);
  }
  for (const auto& [action, command] : actions) {
    if (command->parsed()) return ero::RunProjectAction(remote, action, project, std::cout, std::cerr);
  }
  if (download->parsed()) {
    return ero::RunDownload(remote, project, download_dir, download_overwrite, std::cout, std::cerr);
  }
  if (workers->parsed()) return ero::RunWorkers(remote, std::cout, std::cerr);
  if (stats->parsed()) return ero::RunStats(remote, project, std::cout, std::cerr);
  return ero::exit_code::kUsage;
}
