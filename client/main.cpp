// ero: the command-line client. Parses flags and hands them to the commands in commands/.
#include <iostream>

#include <CLI/CLI.hpp>

#include "commands/simulate_command.h"

int main(int argc, char** argv) {
  CLI::App app{"ero: evolve the bodies and brains of virtual creatures"};
  app.require_subcommand(1);

  ero::SimulateArgs simulate;
  CLI::App* sim = app.add_subcommand("simulate", "Evaluate one saved genome and print its fitness");
  sim->add_option("genome", simulate.genome_paths, "Genome files (JSON)")->required();
  sim->add_option("--env", simulate.environment, "Environment: water, sea-floor, low-viscosity")
      ->capture_default_str();
  sim->add_option("--seconds", simulate.seconds, "Simulated seconds")->capture_default_str();
  sim->add_option("--fitness", simulate.fitness, "Fitness measure: distance or speed")
      ->capture_default_str();
  sim->add_option("--seed", simulate.seed, "Evaluation seed")->capture_default_str();
  sim->add_flag("--json", simulate.json, "Print each result as one line of JSON");
  sim->add_option("--trajectory", simulate.trajectory_path,
                  "Write every part's pose at every step to this CSV file (one genome only)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (sim->parsed()) return ero::RunSimulate(simulate, std::cout, std::cerr);
  return 1;
}
