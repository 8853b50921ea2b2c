// `ero experiment SPEC...`: several configurations (specs, optionally each under several
// algorithms), each over several seeds, optionally scaled down, in this process; then a summary
// table (mean and standard deviation of the first and final best fitness, behaviour coverage,
// generations to a target fitness) and Welch's t-test p-values between configurations, as CSV
// and Markdown. With cross environments, each run's best of every generation is also tested in
// each of them (cross_environments.csv in the run's folder) and the minimum is compared.
#pragma once

#include <atomic>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace ero {

struct ExperimentArgs {
  std::vector<std::string> spec_paths;
  int seeds = 5;                          // seeds 1..seeds
  std::vector<std::string> algorithms;    // neat, ga, random; empty: each spec's own
  std::optional<int> population;          // scale-down overrides
  std::optional<int> generations;
  std::optional<double> seconds;
  std::optional<double> target;           // report the generation each run first reaches it
  // 3.4's one-environment baselines: every generation's best is evaluated in each of these
  // environments and the minimum is what the summary and the t-tests compare.
  std::vector<std::string> cross_environments;
  int threads = 0;                        // 0: one per hardware thread
  // Runs side by side, the threads shared out among them (1..threads): on a machine of many
  // cores, so that one run's generation boundaries do not leave them all idle. Each run's
  // results are the same either way; the lines come as the runs end.
  int parallel = 1;
  std::string out = "results/experiment";
  bool overwrite = false;
  const std::atomic<bool>* interrupted = nullptr;  // set: stop, keeping the state (a signal)
};

// 0 on success; seeds already finished in `out` are read back, an unfinished one goes on where
// it stopped. Exit codes as `ero run`'s (run_command.h).
int RunExperiment(const ExperimentArgs& args, std::ostream& out, std::ostream& err);

}  // namespace ero
