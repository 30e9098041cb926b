// Counting operator new in a test program: the replacement allocation functions and the
// counter they bump while counting is on. Include from exactly one source file of a test
// binary (the replacements are the program's own, defined once); the other sources of that
// binary see the counter through this header's declarations only if they include it too, so
// keep the allocation tests in that one file.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace armlab::test {

inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};

// The operator new calls while f() runs.
template <class F>
long AllocationsDuring(F&& f) {
  g_allocations = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_allocations.load();
}

}  // namespace armlab::test

// GCC's -Wmismatched-new-delete misreads the malloc/free pair once these are inlined into
// gtest's factories.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t size) {
  if (armlab::test::g_counting.load(std::memory_order_relaxed))
    armlab::test::g_allocations.fetch_add(1);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
