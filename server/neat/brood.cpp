#include "server/neat/brood.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "common/genome/genome_validation.h"
#include "server/neat/creature_operators.h"

namespace ero {
namespace {

constexpr std::uint32_t kNoMore = 1;
// The checking thread sleeps while it has caught up; it is woken for each of the first few
// children (the first tasks of a streamed generation wait for them), then every so many or
// after so long, whichever comes first (an evolved child takes tens of microseconds to make, a
// small one a few, and a wake-up a few: it was every 4 children), and at the end.
constexpr std::size_t kWakeFirst = 4;
constexpr std::size_t kWakeEvery = 32;
constexpr std::chrono::microseconds kWakeAfter{200};
constexpr std::size_t kMostPublished = std::size_t{1} << 30;

}  // namespace

Brood::Brood(std::size_t capacity, const GenomeLimits& limits, Ready ready)
    : limits_(limits),
      ready_(std::move(ready)),
      individuals_(std::min(capacity, kMostPublished)),
      markings_(individuals_.size()),
      check_(individuals_.size(), 0) {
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
  }
  individuals_[size_] = std::move(individual);
  markings_[size_] = markings;
  check_[size_] = check ? 1 : 0;
  ++size_;
  if (!checker_.joinable()) return;
  published_.store(static_cast<std::uint32_t>(size_ << 1), std::memory_order_release);
  const auto now = std::chrono::steady_clock::now();
  if (size_ <= kWakeFirst || size_ - woken_size_ >= kWakeEvery || now - woken_at_ >= kWakeAfter) {
    woken_size_ = size_;
    woken_at_ = now;
    published_.notify_one();
  }
}

void Brood::Check() {
  for (;;) {
    const std::uint32_t published = published_.load(std::memory_order_acquire);
    while (checked_ < (published >> 1)) Settle(checked_++);
    if (published & kNoMore) return;
    published_.wait(published, std::memory_order_acquire);
  }
}

void Brood::Settle(std::size_t i) {
  Individual& individual = individuals_[i];
  if (check_[i] && !ValidateGenome(individual.genome, limits_).ok()) {
    // Numbered from the counters as they stood after the child was made: a scratch copy,
    // so the project's counters and every later child are as if it had kept the rules.
    MarkingCounters scratch = markings_[i];
    individual.genome = MinimalCreature(scratch);
    individual.valid = false;
    individual.parts = 1;
    ++replaced_;
  }
  if (ready_) ready_(i, individual);
}

void Brood::Stop() {
  if (!checker_.joinable()) return;
  published_.store(static_cast<std::uint32_t>(size_ << 1) | kNoMore, std::memory_order_release);
  published_.notify_one();
  checker_.join();
}

std::vector<Individual> Brood::Take(int* replaced) {
  Stop();
  while (checked_ < size_) Settle(checked_++);  // (those beyond the capacity)
  if (replaced) *replaced = replaced_;
  individuals_.resize(size_);
  std::vector<Individual> taken = std::exchange(individuals_, {});
  markings_.clear();
  check_.clear();
  size_ = 0;
  woken_size_ = 0;
  checked_ = 0;
  replaced_ = 0;
  return taken;
}

}  // namespace ero
