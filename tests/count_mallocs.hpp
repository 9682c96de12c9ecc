#pragma once
// Counts every heap allocation of the process while g_counting is set, for "allocates nothing"
// tests: Eigen's heap goes through malloc, not operator new, so malloc is what must be counted.
// Include it in exactly one source file of a test executable.
//  - Normal builds: glibc lets the executable replace malloc and its relatives; the replacements
//    count and call glibc's own (__libc_*).
//  - AddressSanitizer builds (scripts/sanitize.sh): ASan owns malloc, and a replacement would hand
//    it glibc's pointers; ASan's allocation hook counts instead.
#include <atomic>
#include <cstddef>

namespace mpm_test {
inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_mallocs{0};
inline void count_malloc() {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace mpm_test

#if defined(__SANITIZE_ADDRESS__)
#define MPM_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MPM_TEST_ASAN 1
#endif
#endif

#if defined(MPM_TEST_ASAN)
#include <sanitizer/allocator_interface.h>
namespace mpm_test {
inline void asan_malloc_hook(const volatile void*, std::size_t) { count_malloc(); }
inline void asan_free_hook(const volatile void*) {}  // ASan takes a pair of hooks or none
inline const int kMallocHookInstalled = __sanitizer_install_malloc_and_free_hooks(asan_malloc_hook, asan_free_hook);
}  // namespace mpm_test
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t n) {
  mpm_test::count_malloc();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  mpm_test::count_malloc();
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  mpm_test::count_malloc();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t a, std::size_t n) {
  mpm_test::count_malloc();
  return __libc_memalign(a, n);
}
void free(void* p) { __libc_free(p); }
}
#endif
