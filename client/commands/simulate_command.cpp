#include "commands/simulate_command.h"

#include <fmt/format.h>

#include <ostream>

#include "commands/trajectory_writer.h"
#include "genome/genome_io.h"
#include "io/proto_json.h"
#include "sim/evaluation.h"
#include "sim/evaluation_proto.h"

namespace ero {

namespace {

void PrintReport(const std::string& path, const EvaluationOptions& options,
                 const EvaluationResult& result, std::ostream& out) {
  const char* unit = options.fitness == FitnessMeasure::kSpeed ? "m/s" : "m";
  out << fmt::format("genome       {}\n", path)
      << fmt::format("environment  {}, {:g} s\n", options.environment.name, options.seconds)
      << fmt::format("parts        {} (volume {:.4g} m^3)\n", result.parts, result.volume)
      << fmt::format("fitness      {:.6g} {}\n", result.fitness, unit)
      << fmt::format("start        ({:.4f}, {:.4f}, {:.4f})\n", result.start_centre.x(),
                     result.start_centre.y(), result.start_centre.z())
      << fmt::format("final        ({:.4f}, {:.4f}, {:.4f})\n", result.final_centre.x(),
                     result.final_centre.y(), result.final_centre.z())
      << fmt::format("steps        {} of {}\n", result.steps, result.max_steps)
      << fmt::format("stopped      {}{}{}\n", StopReasonName(result.stop_reason),
                     result.stop_detail.empty() ? "" : ": ", result.stop_detail);
}

}  // namespace

int RunSimulate(const SimulateArgs& args, std::ostream& out, std::ostream& err) {
  EvaluationOptions options;
  const auto environment = Environment::Named(args.environment);
  if (!environment) {
    err << "error: --env: unknown environment '" << args.environment
        << "' (choose water, sea-floor or low-viscosity)\n";
    return 1;
  }
  options.environment = *environment;
  options.seconds = args.seconds;
  if (args.fitness == "distance") {
    options.fitness = FitnessMeasure::kDistance;
  } else if (args.fitness == "speed") {
    options.fitness = FitnessMeasure::kSpeed;
  } else {
    err << "error: --fitness: unknown measure '" << args.fitness << "' (choose distance or speed)\n";
    return 1;
  }

  if (const Status s = ValidateEvaluationOptions(options); !s.ok()) {
    // The only option a user sets here that can be out of range is the duration.
    err << "error: --" << s.message() << "\n";
    return 1;
  }
  if (args.genome_paths.empty()) {
    err << "error: no genome file given\n";
    return 1;
  }
  if (!args.trajectory_path.empty() && args.genome_paths.size() != 1) {
    err << "error: --trajectory: needs exactly one genome, got " << args.genome_paths.size()
        << "\n";
    return 1;
  }
  // Load everything first, so a bad file stops the command before any simulation.
  std::vector<Genome> genomes;
  for (const std::string& path : args.genome_paths) {
    StatusOr<Genome> genome = LoadGenomeFile(path);
    if (!genome.ok()) {
      err << "error: " << genome.status().message() << "\n";
      return 1;
    }
    genomes.push_back(*std::move(genome));
  }

  std::unique_ptr<TrajectoryWriter> trajectory;
  if (!args.trajectory_path.empty()) {
    trajectory = std::make_unique<TrajectoryWriter>(args.trajectory_path);
    if (const Status s = trajectory->status(); !s.ok()) {
      err << "error: --trajectory: " << s.message() << "\n";
      return 1;
    }
  }

  const bool table = genomes.size() > 1 && !args.json;
  if (table) out << fmt::format("{:<40} {:>6} {:>12} {:>11}  {}\n", "genome", "parts",
                                "fitness", "steps", "stopped");
  for (std::size_t i = 0; i < genomes.size(); ++i) {
    const EvaluationResult result = Evaluate(genomes[i], options, args.seed, trajectory.get());
    if (args.json) {
      out << ToJson(ToProto(result), false, true) << "\n";
    } else if (table) {
      out << fmt::format("{:<40} {:>6} {:>12.6g} {:>5}/{:<5}  {}\n", args.genome_paths[i],
                         result.parts, result.fitness, result.steps, result.max_steps,
                         StopReasonName(result.stop_reason));
    } else {
      PrintReport(args.genome_paths[i], options, result, out);
    }
  }
  if (trajectory) {
    if (const Status s = trajectory->status(); !s.ok()) {
      err << "error: --trajectory: " << s.message() << "\n";
      return 1;
    }
  }
  return 0;
}

}  // namespace ero
