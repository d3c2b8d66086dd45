// etsdre/synthesis/common/parallel.h — independent batch jobs on a small thread pool.
//
// Monte Carlo runs, tuning populations and region-of-attraction samples are independent and
// seeded per job (the job index picks the seed), so results do not depend on the thread count
// or on scheduling. ParallelFor runs fn(i) for i in [0, n) on `threads` workers (0: the
// machine's hardware concurrency) pulling indices from a shared counter, and calls
// `progress(done, n)` from the calling thread about every 100 ms (for a terminal display).
// The first exception thrown by a job is rethrown after all workers stopped.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace etsdre {

inline int DefaultThreadCount() {
  const unsigned h = std::thread::hardware_concurrency();
  return h == 0 ? 2 : static_cast<int>(h);
}

inline void ParallelFor(int n, int threads, const std::function<void(int)>& fn,
                        const std::function<void(int, int)>& progress = {}) {
  if (n <= 0) return;
  if (threads <= 0) threads = DefaultThreadCount();
  threads = std::min(threads, n);
  std::atomic<int> next{0}, done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= n || failed.load()) return;
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
      done.fetch_add(1);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  if (progress) {
    // The calling thread reports progress while it also works between reports.
    std::thread self(worker);
    while (done.load() < n && !failed.load()) {
      progress(done.load(), n);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    self.join();
  } else {
    worker();
  }
  for (auto& t : pool) t.join();
  if (progress) progress(done.load(), n);
  if (error) std::rethrow_exception(error);
}

}  // namespace etsdre
