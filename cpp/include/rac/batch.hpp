// rac/batch.hpp: a batch of independent jobs on a pool of std::threads, and the error
// that names the job that failed. Used by the study (rac/study.hpp) and the Python
// bindings' batch calls; it depends on nothing of rac, so including it costs nothing of
// the closed loops' compile time.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace rac {

/// Run `index` of a batch failed; the original exception is kept as `cause`.
class BatchError : public std::runtime_error {
 public:
  BatchError(std::size_t index, std::size_t size, std::exception_ptr cause, const std::string& what)
      : std::runtime_error("run " + std::to_string(index) + " of " + std::to_string(size) + ": " + what),
        index_(index), cause_(std::move(cause)) {}
  std::size_t index() const noexcept { return index_; }
  const std::exception_ptr& cause() const noexcept { return cause_; }

 private:
  std::size_t index_;
  std::exception_ptr cause_;
};

/// job(i) for every i in [0, n) on a pool of `threads` std::threads, the caller's
/// among them. Nothing escapes a thread (no std::terminate): the first exception of a
/// job sets `stop`, no further job starts, and once every thread has joined it is
/// rethrown as BatchError naming the run. Jobs read `stop` to end early (a Ctrl-C seen
/// by the caller's watcher sets it too). `done` (optional) counts finished jobs.
template <typename Job>
void run_batch(std::size_t n, int threads, std::atomic<bool>& stop, Job&& job,
               std::atomic<std::size_t>* done = nullptr) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr first;
  std::size_t first_index = 0;
  std::string first_what;
  std::atomic_flag failed = ATOMIC_FLAG_INIT;
  auto work = [&]() noexcept {
    for (std::size_t i; !stop.load(std::memory_order_relaxed) && (i = next.fetch_add(1)) < n;) {
      try {
        job(i);
      } catch (...) {
        if (!failed.test_and_set()) {  // the first failure wins; the others are dropped
          first = std::current_exception();
          first_index = i;
          try {
            throw;
          } catch (const std::exception& e) {
            first_what = e.what();
          } catch (...) {
            first_what = "unknown exception";
          }
        }
        stop.store(true);
      }
      if (done) done->fetch_add(1);
    }
  };
  const int nt = std::max(1, std::min<int>(threads, static_cast<int>(std::min<std::size_t>(n, 1 << 20))));
  std::vector<std::thread> pool;
  try {
    pool.reserve(static_cast<std::size_t>(nt));
    for (int k = 1; k < nt; ++k) pool.emplace_back(work);
  } catch (...) {  // no thread (or no memory for one): stop the ones running, then report
    stop.store(true);
    for (auto& th : pool) th.join();
    throw;
  }
  work();
  for (auto& th : pool) th.join();
  if (first) throw BatchError(first_index, n, first, first_what);
}

}  // namespace rac
