// Simulation speed: creature-steps per second for hinge chains of 1, 5, 10, 20 and 40 boxes.
//
// For each size it times, on the same bodies and joints:
//   bare     collisions + ODE QuickStep only (Simulation::StepBare), creature at rest;
//   passive  our full step (sensors, network, effectors, drag, watchdog) with a silent network,
//            so the bodies stay at rest exactly as in `bare`: the ratio passive/bare is our
//            overhead per step;
//   swimming our full step with an oscillator in every part, the creature moving (contacts and
//            joint stops come and go, so ODE's own work changes too).
//
// Each rate is the median of 7 rounds in which the three variants take turns, so that a busy
// neighbour or a frequency change hits all three alike.
//
//   sim_bench [--seconds S]   (S: wall-clock seconds per variant and size, default 1.5)
//   sim_bench --run BOXES bare|passive|swimming STEPS
//       runs exactly STEPS steps of one variant and prints nothing: for instruction counts,
//       which do not depend on the machine's load, e.g.
//       valgrind --tool=callgrind build/bench/sim_bench --run 10 passive 20000
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "common/phenotype/phenotype.h"
#include "worker/sim/simulation.h"

namespace {

using Clock = std::chrono::steady_clock;

// A chain of `boxes` boxes joined by hinges; with `actuated`, each joint is driven by an
// oscillator in its child part.
ero::Genome Chain(int boxes, bool actuated) {
  ero::Genome g;
  g.root = 1;
  for (int i = 0; i < boxes; ++i) {
    ero::MorphNode node;
    node.marking = static_cast<std::uint32_t>(i + 1);
    node.size = {0.4, 0.2, 0.2};
    node.joint = ero::JointType::kHinge;
    if (actuated && i > 0) {
      node.network.neurons = {ero::Neuron{1, ero::TransferFunction::kOscWave, 0.0}};
      node.network.connections = {
          ero::NeuralConnection{{ero::EndpointKind::kConstant, 0}, {ero::EndpointKind::kNeuron, 1},
                                0, 1.0 + 0.05 * i, true},
          ero::NeuralConnection{{ero::EndpointKind::kNeuron, 1}, {ero::EndpointKind::kEffector, 0},
                                0, 0.25, true}};
    }
    g.nodes.push_back(node);
    if (i > 0) {
      ero::MorphConnection c;
      c.marking = static_cast<std::uint32_t>(i);
      c.source = static_cast<std::uint32_t>(i);
      c.target = static_cast<std::uint32_t>(i + 1);
      c.parent_anchor = {0.0, 0.0};
      c.child_anchor = {3.141592653589793, 0.0};
      g.connections.push_back(c);
    }
  }
  return g;
}

// Steps per second of `step` over about `seconds` of wall-clock time, in batches of 200.
template <typename Step>
double Rate(double seconds, Step step) {
  long steps = 0;
  const auto start = Clock::now();
  double elapsed = 0.0;
  while (elapsed < seconds) {
    for (int i = 0; i < 200; ++i) step();
    steps += 200;
    elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  }
  return static_cast<double>(steps) / elapsed;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 1.5;
  ero::EvaluationOptions options;
  // A long test so the watchdog never ends a measurement.
  options.seconds = 1e6;
  // The chain's oscillators drive every joint at full strength: at the default torque (8) its
  // joints open past the watchdog's 0.05 m within seconds, so the benchmark keeps the torque it
  // was first measured with, and its rates stay comparable across the change of default.
  options.physics.torque_per_mass = 4.0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (arg == "--run" && i + 3 < argc) {
      const int boxes = std::atoi(argv[i + 1]);
      const std::string variant = argv[i + 2];
      const long steps = std::atol(argv[i + 3]);
      const ero::Genome genome = Chain(boxes, variant == "swimming");
      const ero::Phenotype phenotype = ero::BuildPhenotype(genome, 64);
      ero::Simulation sim(genome, phenotype, options, 1);
      for (long s = 0; s < steps; ++s) {
        if (variant == "bare") {
          sim.StepBare();
        } else {
          sim.Step();
        }
      }
      return 0;
    }
  }

  std::printf("%6s %14s %14s %14s %10s %10s\n", "boxes", "bare steps/s", "passive/s",
              "swimming/s", "passive", "swimming");
  std::printf("%6s %14s %14s %14s %10s %10s\n", "", "", "", "", "/bare", "/bare");
  for (int boxes : {1, 5, 10, 20, 40}) {
    const ero::Genome passive_genome = Chain(boxes, false);
    const ero::Genome swimming_genome = Chain(boxes, true);
    const ero::Phenotype phenotype = ero::BuildPhenotype(passive_genome, 64);

    ero::Simulation bare(passive_genome, phenotype, options, 1);
    ero::Simulation passive(passive_genome, phenotype, options, 1);
    ero::Simulation swimming(swimming_genome, phenotype, options, 1);
    constexpr int kRounds = 7;
    std::vector<double> bare_rates, passive_rates, swimming_rates;
    for (int round = 0; round < kRounds; ++round) {
      bare_rates.push_back(Rate(seconds / kRounds, [&] { bare.StepBare(); }));
      passive_rates.push_back(Rate(seconds / kRounds, [&] { passive.Step(); }));
      swimming_rates.push_back(Rate(seconds / kRounds, [&] { swimming.Step(); }));
    }
    const double bare_rate = Median(bare_rates);
    const double passive_rate = Median(passive_rates);
    const double swimming_rate = Median(swimming_rates);
    if (swimming.stop()) {
      std::printf("  (swimming run stopped: %s)\n", swimming.stop()->detail.c_str());
    }
    // Cost per step relative to bare ODE: rate_bare / rate_ours.
    std::printf("%6d %14.0f %14.0f %14.0f %9.2fx %9.2fx\n", boxes, bare_rate, passive_rate,
                swimming_rate, bare_rate / passive_rate, bare_rate / swimming_rate);
  }
  return 0;
}
