#include "server/neat/brood.h"

#include <algorithm>
#include <utility>

#include "common/genome/genome_validation.h"
#include "server/neat/creature_operators.h"

namespace ero {
namespace {

constexpr std::uint32_t kNoMore = 1;
// The checking thread sleeps while it has caught up; it is woken every few children (a child
// takes tens of microseconds to make, a wake-up a few), and at the end.
constexpr std::size_t kWakeEvery = 4;
constexpr std::size_t kMostPublished = std::size_t{1} << 30;

}  // namespace

Brood::Brood(std::size_t capacity, const GenomeLimits& limits)
    : limits_(limits),
      individuals_(std::min(capacity, kMostPublished)),
      markings_(individuals_.size()),
      check_(individuals_.size(), 0),
      broken_(individuals_.size(), 0) {
  if (!individuals_.empty()) checker_ = std::thread([this] { Check(); });
}

Brood::~Brood() { Stop(); }

void Brood::AddChild(Individual child, const MarkingCounters& markings) {
  Add(std::move(child), true, markings);
}

void Brood::AddCopy(Individual copy) { Add(std::move(copy), false, MarkingCounters{}); }

void Brood::Add(Individual individual, bool check, const MarkingCounters& markings) {
  if (size_ == individuals_.size()) {
    // Full: the checking thread stops (having checked all before), the rest are checked in Take.
    Stop();
    individuals_.emplace_back();
    markings_.emplace_back();
    check_.push_back(0);
    broken_.push_back(0);
  }
  individuals_[size_] = std::move(individual);
  markings_[size_] = markings;
  check_[size_] = check ? 1 : 0;
  ++size_;
  if (!checker_.joinable()) return;
  published_.store(static_cast<std::uint32_t>(size_ << 1), std::memory_order_release);
  if (size_ % kWakeEvery == 0) published_.notify_one();
}

void Brood::Check() {
  std::size_t checked = 0;
  for (;;) {
    const std::uint32_t published = published_.load(std::memory_order_acquire);
    for (const std::size_t ready = published >> 1; checked < ready; ++checked) {
      if (check_[checked]) {
        broken_[checked] = ValidateGenome(individuals_[checked].genome, limits_).ok() ? 0 : 1;
      }
    }
    if (published & kNoMore) break;
    published_.wait(published, std::memory_order_acquire);
  }
  checked_ = checked;
}

void Brood::Stop() {
  if (!checker_.joinable()) return;
  published_.store(static_cast<std::uint32_t>(size_ << 1) | kNoMore, std::memory_order_release);
  published_.notify_one();
  checker_.join();
}

std::vector<Individual> Brood::Take(int* replaced) {
  Stop();
  int count = 0;
  for (std::size_t i = 0; i < size_; ++i) {
    if (!check_[i]) continue;
    const bool broken = i < checked_ ? broken_[i] != 0
                                     : !ValidateGenome(individuals_[i].genome, limits_).ok();
    if (!broken) continue;
    // Numbered from the counters as they stood after the child was made: a scratch copy,
    // so the project's counters and every later child are as if it had kept the rules.
    MarkingCounters scratch = markings_[i];
    individuals_[i].genome = MinimalCreature(scratch);
    individuals_[i].valid = false;
    individuals_[i].parts = 1;
    ++count;
  }
  if (replaced) *replaced = count;
  individuals_.resize(size_);
  std::vector<Individual> taken = std::exchange(individuals_, {});
  markings_.clear();
  check_.clear();
  broken_.clear();
  size_ = 0;
  checked_ = 0;
  return taken;
}

}  // namespace ero
