// The project's three historical-marking counters (2.4.4): morphological nodes, morphological
// connections, neurons. Each holds the last marking handed out; markings start at 1.
#pragma once

#include <algorithm>
#include <cstdint>

namespace ero {

struct MarkingCounters {
  std::uint32_t node = 0;
  std::uint32_t connection = 0;
  std::uint32_t neuron = 0;

  std::uint32_t NextNode() { return ++node; }
  std::uint32_t NextConnection() { return ++connection; }
  std::uint32_t NextNeuron() { return ++neuron; }

  // The larger of each counter: after creatures were built from copies of one starting point.
  void Merge(const MarkingCounters& other) {
    node = std::max(node, other.node);
    connection = std::max(connection, other.connection);
    neuron = std::max(neuron, other.neuron);
  }

  friend bool operator==(const MarkingCounters&, const MarkingCounters&) = default;
};

}  // namespace ero
