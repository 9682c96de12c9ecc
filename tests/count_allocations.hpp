#pragma once
// A counting global operator new/delete for "allocates nothing" tests. Include it in exactly one
// source file of a test executable (it replaces the global operators). The pair is malloc/free
// underneath; GCC 12 flags the replaced delete's free() at every inlined std::allocator site (a
// false positive), hence the pragma.
#include <atomic>
#include <cstdlib>
#include <new>

#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace mpm_test {
inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_allocations{0};

// Counts heap allocations through operator new while it lives.
struct CountAllocations {
  CountAllocations() {
    g_allocations = 0;
    g_counting = true;
  }
  ~CountAllocations() { g_counting = false; }
  long count() const { return g_allocations.load(); }
};
}  // namespace mpm_test

void* operator new(std::size_t n) {
  if (mpm_test::g_counting.load()) ++mpm_test::g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
