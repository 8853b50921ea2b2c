// Ranges every genome must respect (thesis 2.2.1, 2.2.2, 3.4.1, and the open points the thesis
// leaves to us, chosen in docs/genome.md). Genetic operators keep genomes inside them; loading
// a genome outside them is an error.
#pragma once

#include <numbers>

namespace ero {

struct GenomeLimits {
  // Body parts (3.4.1).
  double max_side = 1.0;      // longest allowed box side in the genotype, metres
  double min_volume = 0.008;  // smallest allowed box volume in the genotype, cubic metres

  // Phenotype graph structure (open point: docs/genome.md).
  int max_recursive_limit = 5;  // recursive limits lie in [1, max_recursive_limit]
  double min_scale = 0.5;       // connection scale factors lie in [min_scale, max_scale]
  double max_scale = 2.0;
  double max_rotation = std::numbers::pi;  // |rotation angle| about n, u, v

  // Controllers (2.2.2).
  double max_weight = 2.0;  // w_max: weights lie in [-w_max, w_max]
  double max_bias = 2.0;    // sigmoid biases lie in [-max_bias, max_bias]

  // Sizes, so that a hostile or broken genome cannot exhaust memory.
  int max_nodes = 64;
  int max_connections = 256;
  int max_neurons = 128;              // per network
  int max_neural_connections = 1024;  // per network
};

// The widest limits a project spec may set (its bounds in server/project/project_spec.cpp):
// what a worker accepts in any task, whatever the project.
inline GenomeLimits WidestGenomeLimits() {
  GenomeLimits l;
  l.max_side = 100;
  l.min_volume = 1e-9;
  l.max_recursive_limit = 100;
  l.min_scale = 0.01;
  l.max_scale = 100;
  l.max_weight = 1e6;
  l.max_bias = 1e6;
  l.max_nodes = 256;
  l.max_connections = 1024;
  l.max_neurons = 512;
  l.max_neural_connections = 4096;
  return l;
}

}  // namespace ero
