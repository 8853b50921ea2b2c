// Parameters of HierarchicalNEAT and its genetic operators. Every field carries the thesis's
// default where it gives one, with the table it comes from; the others are open points chosen
// in docs/evolution.md. The project spec (proto/ero/v1/spec.proto) mirrors these structs.
#pragma once

#include <vector>

#include "common/genome/genome.h"
#include "common/genome/genome_limits.h"

namespace ero {

// Algorithm A.1.1 and Table A.1: random creatures.
struct CreatureGenerationParameters {
  int node_count = 3;                       // Table A.1: nodes, the root included
  int connection_count = 3;                 // Table A.1: connections in the graph
  double terminal_probability = 0.2;        // Table A.1
  double reflections_per_connection = 0.1;  // Table A.1: mean enabled reflection flags
  // Open points (docs/evolution.md): the ranges new values are drawn from.
  double min_side = 0.1;               // box sides uniform in [min_side, max_side] ...
  double max_side = 1.0;               // ... redrawn until the volume is large enough
  int max_initial_recursive_limit = 3; // recursive limits uniform in [1, this]
  double max_initial_tilt = 0.785398;  // rotation angles uniform in [-this, this] (pi/4)
  double min_initial_scale = 0.8;      // scale uniform in [min, max]
  double max_initial_scale = 1.2;
};

// Algorithm A.2.1 and Table A.3: random neural networks.
struct NetworkGenerationParameters {
  int neuron_count = 0;        // Table A.3
  double saturation = 0.6;     // Table A.3: new connections per neuron or output input (60 %)
  bool garbage_collection = true;  // Table A.3: drop neurons no input reaches
  std::vector<TransferFunction> functions = {TransferFunction::kSigmoid};  // Table A.3
  int connection_trials = 5;   // Table A.4: attempts at a new non-recurrent connection
};

// Algorithm A.2.2 and Table A.4: network mutation.
struct NetworkMutationParameters {
  double add_neuron_probability = 0.03;      // Table A.4
  double add_connection_probability = 0.1;   // Table A.4
  int connection_trials = 5;                 // Table A.4
  double function_change_probability = 0.1;  // Table A.4, per neuron
  double disable_flip_probability = 0.1;     // Table A.4, per neuron or output input
  double weight_mutation_probability = 0.3;  // Table A.4, per connection
  double weight_replacement_probability = 0.1;  // Table A.4, per mutated weight
  double weight_perturbation = 0.25;         // Table A.4: x, normal with sd x / 2
  double bias_mutation_probability = 0.3;    // Table A.4, per sigmoid neuron
  double bias_perturbation = 0.1;            // Table A.4: y, normal with sd y / 2
  // The functions mutation picks from (open point: Table 2.2's three; Table A.3's {sigmoid}
  // only for random generation, else no oscillator could ever appear).
  std::vector<TransferFunction> functions = {TransferFunction::kSigmoid,
                                             TransferFunction::kOscSaw,
                                             TransferFunction::kOscWave};
};

// Algorithm A.1.2 and Table A.2: morphology mutation.
struct MorphologyMutationParameters {
  double value_replacement_probability = 0.1;  // Table A.2
  double value_perturbation = 0.25;            // Table A.2: x, normal sd x / 2 of the range
  double add_node_probability = 0.05;          // Table A.2
  double add_connection_probability = 0.02;    // Table A.2
  double morphology_amount = 1.0;              // Table A.2: k_m
  double structure_amount = 5.0;               // Table A.2: k_p
  double controller_amount = 10.0;             // Table A.2: k_c
};

// Compatibility distance of networks (2.4.3) and creatures (2.4.4); open points.
struct DistanceParameters {
  // Networks (2.4.3).
  double network_t = 0.5;  // nodes against connections
  double network_s = 0.5;  // weights against disabled flags
  int network_n_max = 3;   // small-network denominators
  int network_c_max = 6;
  // Creatures (2.4.4).
  double w_p = 1.0;  // phenotype-graph structure
  double w_m = 1.0;  // morphology
  double w_c = 2.0;  // controllers
  double creature_t = 0.5;  // nodes against connections
  int creature_n_max = 3;
  int creature_c_max = 3;
};

// Table 2.3 and 2.4.2: speciation and selection.
struct SpeciationParameters {
  double interspecies_probability = 0.1;     // Table 2.3
  double mutation_only_fraction = 0.25;      // Table 2.3 (the other 75 % recombine)
  double mutation_after_recombination = 0.8; // Table 2.3
  int max_stagnation = 15;                   // Table 2.3, generations
  int youth_age = 10;                        // Table 2.3, generations
  double youth_bonus = 1.5;                  // Table 2.3: c_youth
  double initial_threshold = 0.5;            // Table 2.3
  bool dynamic_threshold = true;             // Table 2.3
  int desired_species = 10;                  // Table 2.3
  double threshold_factor = 0.7;             // 2.4.2: multiply or divide by this
  double elite_fraction = 0.2;               // 2.4.2: truncation selection from the best r %
};

// The standard genetic algorithm baseline (2.4.1, after Sims 1994): no species; parents drawn
// from the best fifth of the whole population.
struct StandardGaParameters {
  double elite_fraction = 0.2;       // Sims: survival ratio 1/5
  double mutation_fraction = 0.4;    // Sims: 40 % asexual
  double crossover_fraction = 0.3;   // Sims: 30 % crossover, the other 30 % grafting
  double mutation_after_mating = 0.8;  // as Table 2.3's mutation after recombination
};

// Everything the evolution core needs besides the population size.
struct NeatParameters {
  CreatureGenerationParameters creature;
  NetworkGenerationParameters network;
  MorphologyMutationParameters morphology_mutation;
  NetworkMutationParameters network_mutation;
  DistanceParameters distance;
  SpeciationParameters speciation;
  StandardGaParameters standard_ga;
  GenomeLimits limits;
  int validity_attempts = 10;  // 2.2.5: new genotypes tried before the last one is kept
};

}  // namespace ero
