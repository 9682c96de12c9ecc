#pragma once
// "Allocates nothing" tests: counts every heap allocation while a flag is set. It counts malloc
// (count_mallocs.hpp), not operator new: Eigen's dynamic-size storage and temporaries go through
// malloc, and until stop 17 an operator-new counter let 18,144 Eigen allocations of one solve go
// unseen. operator new itself ends in malloc, so it is counted as well. Include it in exactly one
// source file of a test executable.
#include "count_mallocs.hpp"

namespace mpm_test {
inline std::atomic<long>& g_allocations = g_mallocs;

// Counts heap allocations while it lives.
struct CountAllocations {
  CountAllocations() {
    g_mallocs = 0;
    g_counting = true;
  }
  ~CountAllocations() { g_counting = false; }
  CountAllocations(const CountAllocations&) = delete;
  CountAllocations& operator=(const CountAllocations&) = delete;
  long count() const { return g_mallocs.load(); }
};
}  // namespace mpm_test
