// A fixed set of threads that run the iterations of a parallel loop. The threads live as long as
// the pool, so thread-local set-up (ODE's per-thread data) happens once per thread.
//
// ParallelFor may be called from one thread at a time.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ero {

class ThreadPool {
 public:
  // `threads` >= 1; with 1 the loop runs on the pool's single thread.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(threads_.size()); }

  // Calls body(i) for every i in [0, n), spread over the threads, and returns when all are done.
  // Which thread runs which i is unspecified; `body` must not depend on it.
  void ParallelFor(std::size_t n, const std::function<void(std::size_t)>& body);

  // The cores this process may use, at least 1: the CPUs it may run on (sched_getaffinity:
  // Slurm's and taskset's CPU sets), and no more than its cgroup's CPU quota rounded up (a
  // container's or Kubernetes pod's CPU limit: cgroup v2 cpu.max of its cgroup and those above,
  // or v1 cpu.cfs_quota_us).
  static int HardwareThreads();
  // The threads a cgroup CPU quota allows, from cpu.max's text ("150000 100000" -> 2); 0 for
  // "max ..." (no limit) or text that is not a quota.
  static int ThreadsOfCpuMax(const std::string& cpu_max);
  // The most threads a command asks for (ero-worker's --threads has the same bound).
  static constexpr int kMaxThreads = 4096;

 private:
  void Work();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(std::size_t)>* body_ = nullptr;
  std::size_t next_ = 0;
  std::size_t end_ = 0;
  std::size_t running_ = 0;
  std::size_t round_ = 0;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace ero
