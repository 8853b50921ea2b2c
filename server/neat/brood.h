// The next generation as it is made, one individual at a time, in order (thesis 2.2.5).
//
// Every new genotype must keep the genome rules (ValidateGenome). One that breaks them would be
// an operator's bug (the operators' tests check every genome they make); it never enters the
// population: it is replaced by a minimal creature, numbered from the marking counters as they
// stood when it was added, and marked invalid. The rules are checked on a thread of the brood's
// own while the next children are made (checking was a third of the reproduction's time), so
// nothing in the generation depends on when a check ends: the same children give the same
// generation, whichever thread ran and whenever.
//
// Each individual is final once checked (a copy at once): the brood can hand them on one by
// one, in order, while the rest are made (Ready; the server queues each child's tasks then).
//
// Not thread-safe: one thread adds and takes; the checking thread only reads what was added
// before (and replaces what breaks the rules, which the adding thread no longer touches).
#pragma once

#include <atomic>
#include <chrono>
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
  // Called with each individual, final, in the order added: on the checking thread, or for
  // those beyond the capacity on the taking one (before Take returns). It must not call the
  // brood.
  using Ready = IndividualReady;

  // Room for `capacity` individuals (the population size): the children are checked in place,
  // so beyond it the rest are checked when taken.
  Brood(std::size_t capacity, const GenomeLimits& limits, Ready ready = {});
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
  // Individual i checked (a child replaced if it breaks the rules) and handed on.
  void Settle(std::size_t i);
  void Stop();

  const GenomeLimits limits_;
  const Ready ready_;
  std::vector<Individual> individuals_;  // [0, size_) added; never reallocated while checking
  std::vector<MarkingCounters> markings_;
  std::vector<char> check_;  // whether individual i is a child to check
  std::size_t size_ = 0;
  // When the checking thread was last woken: at which size, and when.
  std::size_t woken_size_ = 0;
  std::chrono::steady_clock::time_point woken_at_{};
  // How far the checks got, and how many were replaced: the checking thread's while it runs.
  std::size_t checked_ = 0;
  int replaced_ = 0;
  // (individuals added) << 1 | (no more coming): what the checking thread may read.
  std::atomic<std::uint32_t> published_{0};
  std::thread checker_;
};

}  // namespace ero
