#include "common/concurrency/thread_pool.h"

#include <algorithm>

namespace ero {

ThreadPool::ThreadPool(int threads) {
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this] { Work(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

int ThreadPool::HardwareThreads() {
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

void ThreadPool::ParallelFor(std::size_t n, const std::function<void(std::size_t)>& body) {
  if (n == 0) return;
  std::unique_lock lock(mutex_);
  body_ = &body;
  next_ = 0;
  end_ = n;
  ++round_;
  wake_.notify_all();
  done_.wait(lock, [&] { return next_ >= end_ && running_ == 0; });
  body_ = nullptr;
}

void ThreadPool::Work() {
  std::size_t seen_round = 0;
  std::unique_lock lock(mutex_);
  while (true) {
    wake_.wait(lock, [&] { return stop_ || (round_ != seen_round && next_ < end_); });
    if (stop_) return;
    seen_round = round_;
    // Take iterations one at a time until the loop is exhausted.
    while (next_ < end_) {
      const std::size_t i = next_++;
      ++running_;
      const auto* body = body_;
      lock.unlock();
      (*body)(i);
      lock.lock();
      --running_;
    }
    if (running_ == 0) done_.notify_all();
  }
}

}  // namespace ero
