// A tiny fork-join pool for the particle loop: Run(f) calls f(t) for t = 0..threads-1, task 0 on
// the calling thread, and returns when all are done. Workers spin briefly, then sleep, between
// rows. Results never depend on the thread count: tasks write disjoint particles.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace wheelslam::frontend {

class WorkerPool {
 public:
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  /// Runs task(t) for every t in [0, threads()); rethrows the first exception of a task.
  void Run(const std::function<void(int)>& task);

 private:
  void WorkerLoop(int index);

  std::vector<std::thread> workers_;
  const std::function<void(int)>* task_ = nullptr;
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> pending_{0};
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  std::vector<std::exception_ptr> errors_;
};

}  // namespace wheelslam::frontend
