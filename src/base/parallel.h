// Independent work items on a few threads (runs of a campaign, Monte Carlo
// trials, two stages of one run). Items are handed out in index order and each writes only its own
// result slot, so what the caller collects does not depend on the thread
// count. The first failure stops further items and is rethrown.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace simucal {

// Calls item(i) for i in [0, n) on `threads` threads, then done(count) under
// a lock after each (for progress; may be empty).
inline void ParallelFor(int n, int threads, const std::function<void(int)>& item,
                        const std::function<void(int)>& done = {}) {
  std::atomic<int> next{0}, finished{0};
  std::mutex lock;
  std::exception_ptr failure;
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) {
      try {
        item(i);
      } catch (...) {
        std::lock_guard<std::mutex> guard(lock);
        if (!failure) failure = std::current_exception();
        next = n;
        return;
      }
      const int count = ++finished;
      if (done) {
        std::lock_guard<std::mutex> guard(lock);
        done(count);
      }
    }
  };
  const int pool_size = std::max(1, std::min(threads, n));
  if (pool_size == 1) {
    // On this thread: no thread to start, and the work's memory comes from
    // the main heap (src/base/huge_page_allocator.h, ReserveHugePageHeap).
    worker();
    if (failure) std::rethrow_exception(failure);
    return;
  }
  std::vector<std::thread> pool;
  for (int k = 0; k < pool_size; ++k) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

// a() and b() at once, a on this thread and b on one more, when threads is
// 2 or more; otherwise a() then b(). Both run to their end, and a's failure
// is rethrown before b's: what the caller sees does not depend on threads.
inline void RunBoth(int threads, const std::function<void()>& a, const std::function<void()>& b) {
  if (threads < 2) {
    a();
    b();
    return;
  }
  std::exception_ptr failure_b;
  std::thread other([&] {
    try {
      b();
    } catch (...) {
      failure_b = std::current_exception();
    }
  });
  std::exception_ptr failure_a;
  try {
    a();
  } catch (...) {
    failure_a = std::current_exception();
  }
  other.join();
  if (failure_a) std::rethrow_exception(failure_a);
  if (failure_b) std::rethrow_exception(failure_b);
}

}  // namespace simucal
