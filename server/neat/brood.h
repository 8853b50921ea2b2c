// The next generation as it is made, one individual at a time, in order (thesis 2.2.5).
//
// Every new genotype must keep the genome rules (ValidateGenome). One that breaks them would be
// an operator's bug (the operators' tests check every genome they make); it never enters the
// population: Take replaces it by a minimal creature, numbered from the marking counters as
// they stood when it was added, and marks it invalid. The rules are checked on a thread of the
// brood's own while the next children are made (checking was a third of the reproduction's
// time), so nothing in the generation depends on when a check ends: the same children give the
// same generation, whichever thread ran and whenever.
//
// Not thread-safe: one thread adds and takes; the checking thread only reads what was added.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

#include "common/genome/genome_limits.h"
#include "server/neat/evolution.h"
#include "server/neat/markings.h"

namespace ero {

class Brood {
 public:
  // Room for `capacity` individuals (the population size): the children are checked in place,
  // so beyond it the rest are checked when taken.
  Brood(std::size_t capacity, const GenomeLimits& limits);
  ~Brood();
  Brood(const Brood&) = delete;
  Brood& operator=(const Brood&) = delete;

  // Adds a new genotype, to be checked; `markings` are the counters after it was made.
  void AddChild(Individual child, const MarkingCounters& markings);
  // Adds a copy of an individual already in the population (not checked again).
  void AddCopy(Individual copy);
  std::size_t size() const { return size_; }

  // Every individual in the order added, a child breaking the genome rules replaced; waits for
  // the checks. `replaced`, when given, receives how many were. The brood is empty after.
  std::vector<Individual> Take(int* replaced = nullptr);

 private:
  void Add(Individual individual, bool check, const MarkingCounters& markings);
  void Check();
  void Stop();

  const GenomeLimits limits_;
  std::vector<Individual> individuals_;  // [0, size_) added; never reallocated while checking
  std::vector<MarkingCounters> markings_;
  std::vector<char> check_;   // whether individual i is a child to check
  std::vector<char> broken_;  // written by the checking thread only, read after it stopped
  std::size_t size_ = 0;
  std::size_t checked_ = 0;  // how far the checking thread got (read after it stopped)
  // (individuals added) << 1 | (no more coming): what the checking thread may read.
  std::atomic<std::uint32_t> published_{0};
  std::thread checker_;
};

}  // namespace ero
