#include "frontend/worker_pool.h"

#include <chrono>

namespace wheelslam::frontend {
namespace {
// Rows follow each other within microseconds: spin that long before sleeping on the condition
// variable (a futex wake-up costs tens of microseconds, more than a row's work).
constexpr auto kSpinTime = std::chrono::microseconds(500);
constexpr auto kPauseTime = std::chrono::microseconds(50);

inline void Pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Calls done() until it is true or kSpinTime has passed; true if done.
template <class F>
bool SpinUntil(F done) {
  const auto start = std::chrono::steady_clock::now();
  for (int spin = 0;; ++spin) {
    if (done()) return true;
    if ((spin & 15) != 15) {
      Pause();
      continue;
    }
    const auto waited = std::chrono::steady_clock::now() - start;
    if (waited > kSpinTime) return false;
    // Past a short while, let an oversubscribed core run the thread we wait for.
    if (waited > kPauseTime) std::this_thread::yield();
  }
}
}  // namespace

WorkerPool::WorkerPool(int threads) : errors_(threads > 1 ? threads : 1) {
  for (int t = 1; t < threads; ++t) workers_.emplace_back([this, t] { WorkerLoop(t); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
    generation_.fetch_add(1);
  }
  wake_.notify_all();
  for (std::thread& w : workers_) w.join();
}

void WorkerPool::Run(const std::function<void(int)>& task) {
  if (workers_.empty()) {
    task(0);
    return;
  }
  task_ = &task;
  pending_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  try {
    task(0);
  } catch (...) {
    errors_[0] = std::current_exception();
  }
  if (!SpinUntil([this] { return pending_.load(std::memory_order_acquire) == 0; })) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_.load(std::memory_order_acquire) == 0; });
  }
  task_ = nullptr;
  for (std::exception_ptr& e : errors_) {
    if (e) {
      std::exception_ptr first = e;
      for (std::exception_ptr& x : errors_) x = nullptr;
      std::rethrow_exception(first);
    }
  }
}

void WorkerPool::WorkerLoop(int index) {
  uint64_t seen = 0;
  for (;;) {
    uint64_t now = seen;
    SpinUntil([&] { return (now = generation_.load(std::memory_order_acquire)) != seen; });
    if (now == seen) {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return generation_.load(std::memory_order_acquire) != seen; });
      now = generation_.load(std::memory_order_acquire);
    }
    seen = now;
    if (stop_.load()) return;
    try {
      (*task_)(index);
    } catch (...) {
      errors_[index] = std::current_exception();
    }
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard<std::mutex> lock(mutex_);
      done_.notify_one();
    }
  }
}

}  // namespace wheelslam::frontend
