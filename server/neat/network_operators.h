// Genetic operators on one neural network (thesis 2.2.2, 2.4.3, Appendix A.2): random
// generation, mutation and recombination (the compatibility distance is in compatibility.h). Every operator keeps the
// network invariants of 2.2.2 (feed-forward, one enabled connection in and out of every neuron,
// weights within range, no duplicate connections) and takes its random stream explicitly.
#pragma once

#include <vector>

#include "common/genome/genome.h"
#include "common/genome/genome_limits.h"
#include "common/random/random.h"
#include "server/neat/markings.h"
#include "server/neat/parameters.h"

namespace ero {

// The ports a connection may start from / end at in a local network or the brain.
std::vector<Endpoint> InputPorts(bool brain);
std::vector<Endpoint> OutputPorts(bool brain);

// True when a connection source -> target would close a cycle through the network's neurons
// (over all connections, enabled or not: a disabled one may be re-enabled).
bool WouldCreateCycle(const NeuralNetwork& network, const Endpoint& source, const Endpoint& target);

// Removes neurons that cannot keep the signal flowing: with `unreachable`, those no input port
// reaches through enabled connections (Table A.3's garbage collection); always, those without an
// enabled incoming or outgoing connection, repeatedly, with their connections.
void PruneNetwork(NeuralNetwork& network, bool unreachable);

// Algorithm A.2.1: `neuron_count` neurons, then for every neuron and output a number of new
// connections from random sources given by the saturation, then garbage collection.
NeuralNetwork RandomNetwork(const NetworkGenerationParameters& params, const GenomeLimits& limits,
                            bool brain, MarkingCounters& markings, Random& rng);

// Algorithm A.2.2: transfer functions and biases, weights, disabled flags, a split neuron, a new
// connection.
void MutateNetwork(NeuralNetwork& network, const NetworkMutationParameters& params,
                   const GenomeLimits& limits, bool brain, MarkingCounters& markings, Random& rng);

// 2.4.3, in place: `child`, a copy of `fitter` on entry (a recombined genome's own network),
// has its neurons matching `other`'s by marking take their transfer function (with its bias)
// from either parent, and its connections matching by (source, target, input) take weight and
// disabled flag from either; a neuron left without an enabled connection in or out gets back
// one that is enabled in `fitter`.
void RecombineNetworkInto(NeuralNetwork& child, const NeuralNetwork& fitter,
                          const NeuralNetwork& other, Random& rng);

}  // namespace ero
