// bench/alloc_count.hpp: count malloc-family calls while a window is open, by
// interposing glibc's allocator in the benchmark executable (the approach of
// tests/cpp/test_no_alloc.cpp; Eigen and operator new both end in malloc).
// Include in exactly one translation unit; build with -fno-builtin-malloc etc.
#pragma once

#include <atomic>
#include <cstddef>

#if defined(__GLIBC__)
#define RAC_BENCH_COUNT_ALLOC 1
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* __libc_memalign(std::size_t, std::size_t);
}
#endif

namespace rac_bench::alloc {
inline std::atomic<bool> g_on{false};
inline std::atomic<long> g_calls{0};
inline void hit() noexcept {
  if (g_on.load(std::memory_order_relaxed)) g_calls.fetch_add(1, std::memory_order_relaxed);
}
inline void start() noexcept {
  g_calls.store(0);
  g_on.store(true);
}
/// Calls counted since start(); -1 where counting is unavailable (not glibc).
inline long stop() noexcept {
  g_on.store(false);
#ifdef RAC_BENCH_COUNT_ALLOC
  return g_calls.load();
#else
  return -1;
#endif
}
}  // namespace rac_bench::alloc

#ifdef RAC_BENCH_COUNT_ALLOC
extern "C" {
void* malloc(std::size_t n) {
  rac_bench::alloc::hit();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  rac_bench::alloc::hit();
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  rac_bench::alloc::hit();
  return __libc_realloc(p, n);
}
void free(void* p) {
  if (p) rac_bench::alloc::hit();
  __libc_free(p);
}
void* memalign(std::size_t a, std::size_t n) {
  rac_bench::alloc::hit();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  rac_bench::alloc::hit();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  rac_bench::alloc::hit();
  void* p = __libc_memalign(a, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#endif
