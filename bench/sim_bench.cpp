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
//   sim_bench [--seconds S]   (S: wall-clock seconds per measurement, default 1)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "phenotype/phenotype.h"
#include "sim/simulation.h"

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

// Steps per second of `step` over about `seconds` of wall-clock time.
template <typename Step>
double Rate(double seconds, Step step) {
  // Warm up, then time whole batches.
  for (int i = 0; i < 200; ++i) step();
  long steps = 0;
  const auto start = Clock::now();
  double elapsed = 0.0;
  while (elapsed < seconds) {
    for (int i = 0; i < 500; ++i) step();
    steps += 500;
    elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  }
  return static_cast<double>(steps) / elapsed;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 1.0;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--seconds" && i + 1 < argc) seconds = std::atof(argv[++i]);
  }
  ero::EvaluationOptions options;
  // A long test so the watchdog never ends a measurement.
  options.seconds = 1e6;

  std::printf("%6s %14s %14s %14s %10s %10s\n", "boxes", "bare steps/s", "passive/s",
              "swimming/s", "passive", "swimming");
  std::printf("%6s %14s %14s %14s %10s %10s\n", "", "", "", "", "/bare", "/bare");
  for (int boxes : {1, 5, 10, 20, 40}) {
    const ero::Genome passive_genome = Chain(boxes, false);
    const ero::Genome swimming_genome = Chain(boxes, true);
    const ero::Phenotype phenotype = ero::BuildPhenotype(passive_genome, 64);

    ero::Simulation bare(passive_genome, phenotype, options, 1);
    const double bare_rate = Rate(seconds, [&] { bare.StepBare(); });
    ero::Simulation passive(passive_genome, phenotype, options, 1);
    const double passive_rate = Rate(seconds, [&] { passive.Step(); });
    ero::Simulation swimming(swimming_genome, phenotype, options, 1);
    const double swimming_rate = Rate(seconds, [&] { swimming.Step(); });
    if (swimming.stop()) {
      std::printf("  (swimming run stopped: %s)\n", swimming.stop()->detail.c_str());
    }
    // Cost per step relative to bare ODE: rate_bare / rate_ours.
    std::printf("%6d %14.0f %14.0f %14.0f %9.2fx %9.2fx\n", boxes, bare_rate, passive_rate,
                swimming_rate, bare_rate / passive_rate, bare_rate / swimming_rate);
  }
  return 0;
}
