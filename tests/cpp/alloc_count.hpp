// tests/cpp/alloc_count.hpp: count malloc-family calls while a window is open, by
// interposing glibc's allocator (malloc, calloc, realloc, free and the aligned
// allocators forward to glibc's __libc_* entry points). Eigen and operator new both
// end in malloc. Used by tests/cpp/test_no_alloc.cpp (STYLE: Drake's limit_malloc)
// and the benchmarks (bench/harness.hpp). Include in exactly one translation unit of
// an executable; build it with -fno-builtin-malloc -fno-builtin-calloc
// -fno-builtin-realloc -fno-builtin-free.
#pragma once

#include <atomic>
#include <cstddef>

#if defined(__GLIBC__)
#define RAC_COUNT_ALLOC 1
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* __libc_memalign(std::size_t, std::size_t);
}
#endif

namespace rac_alloc_count {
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
#ifdef RAC_COUNT_ALLOC
  return g_calls.load();
#else
  return -1;
#endif
}
}  // namespace rac_alloc_count

#ifdef RAC_COUNT_ALLOC
extern "C" {
void* malloc(std::size_t n) {
  rac_alloc_count::hit();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  rac_alloc_count::hit();
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  rac_alloc_count::hit();
  return __libc_realloc(p, n);
}
void free(void* p) {
  if (p) rac_alloc_count::hit();
  __libc_free(p);
}
void* memalign(std::size_t a, std::size_t n) {
  rac_alloc_count::hit();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  rac_alloc_count::hit();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  rac_alloc_count::hit();
  void* p = __libc_memalign(a, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#endif
