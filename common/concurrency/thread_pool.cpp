#include "common/concurrency/thread_pool.h"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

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

namespace {

std::string FirstLine(const char* path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

}  // namespace

int ThreadPool::ThreadsOfCpuMax(const std::string& cpu_max) {
  std::istringstream in(cpu_max);
  std::string quota;
  double period = 0;
  if (!(in >> quota >> period) || quota == "max" || period <= 0) return 0;
  try {
    const double q = std::stod(quota);
    return q > 0 ? static_cast<int>(std::ceil(q / period - 1e-9)) : 0;
  } catch (const std::exception&) {
    return 0;
  }
}

int ThreadPool::HardwareThreads() {
  int threads = static_cast<int>(std::thread::hardware_concurrency());
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) threads = CPU_COUNT(&set);
  // cgroup v2: this process's cgroup (/proc/self/cgroup's "0::/PATH") and every one above it;
  // the tightest quota holds.
  int quota = 0;
  std::ifstream cgroups("/proc/self/cgroup");
  for (std::string line; std::getline(cgroups, line);) {
    if (line.rfind("0::", 0) != 0) continue;
    const std::filesystem::path root = "/sys/fs/cgroup";
    std::filesystem::path dir = (root / line.substr(3).erase(0, 1)).lexically_normal();
    for (;; dir = dir.parent_path()) {
      const int here = ThreadsOfCpuMax(FirstLine((dir / "cpu.max").c_str()));
      if (here > 0) quota = quota == 0 ? here : std::min(quota, here);
      if (dir.string().size() <= root.string().size()) break;
    }
  }
  if (quota == 0) {
    // cgroup v1: the quota and the period in two files; -1: no limit.
    quota = ThreadsOfCpuMax(FirstLine("/sys/fs/cgroup/cpu/cpu.cfs_quota_us") + " " +
                            FirstLine("/sys/fs/cgroup/cpu/cpu.cfs_period_us"));
  }
  if (quota > 0) threads = std::min(threads, quota);
  return std::max(1, threads);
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
