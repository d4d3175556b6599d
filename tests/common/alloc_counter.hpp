// alloc_counter.hpp - a counting global operator new for the tests that prove
// "no allocation in the loop" (optimizer iterate/shift, simulator cycles, map updates).
//
// Usage. A program may define the replaceable global operator new/delete only
// once, so:
//   * EXACTLY ONE .cpp of a test binary writes
//         #define MPPI_TEST_ALLOC_COUNTER_DEFINE_OPERATORS
//         #include "common/alloc_counter.hpp"
//     which emits the replacement operators (all throwing, nothrow, array and
//     aligned forms; sized deletes included) for the whole binary;
//   * any other .cpp of the same binary includes the header WITHOUT the define
//     and gets the counting API only. Two defining .cpp files in one binary is
//     a link error (multiple definition of operator new), never a silent mistake.
//
// Counting is off until an AllocationScope is opened; while one is open every
// allocation through operator new, on any thread, is counted:
//     mppi_test::AllocationScope scope;
//     loop_body();
//     EXPECT_EQ(scope.stop(), 0);
// The replacements are malloc-backed (aligned forms: aligned_alloc) and pair
// with free; GCC's -Wmismatched-new-delete, which cannot see that pairing, is
// switched off in the defining file.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace mppi_test {
namespace alloc_detail {
// Constant-initialised (constexpr constructors): valid for allocations made
// during static initialisation, before main.
inline std::atomic<long> total{0};  // allocations counted so far
inline std::atomic<int> open_scopes{0};

inline void note() noexcept {
  if (open_scopes.load(std::memory_order_relaxed) > 0) total.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace alloc_detail

/// Counts the allocations (operator new, every thread) made while it is open.
/// Requires the binary's replacement operators (see the top of this file).
class AllocationScope {
 public:
  AllocationScope() : start_(alloc_detail::total.load()) { alloc_detail::open_scopes.fetch_add(1); }
  ~AllocationScope() { stop(); }
  AllocationScope(const AllocationScope&) = delete;
  AllocationScope& operator=(const AllocationScope&) = delete;
  /// Allocations counted since this scope opened (so far, if still open).
  long allocations() const { return (open_ ? alloc_detail::total.load() : end_) - start_; }
  /// Stops counting for this scope and returns its count; later calls return the same.
  long stop() {
    if (open_) {
      end_ = alloc_detail::total.load();
      open_ = false;
      alloc_detail::open_scopes.fetch_sub(1);
    }
    return end_ - start_;
  }

 private:
  long start_;
  long end_ = 0;
  bool open_ = true;
};

}  // namespace mppi_test

#ifdef MPPI_TEST_ALLOC_COUNTER_DEFINE_OPERATORS
#ifdef MPPI_TEST_ALLOC_COUNTER_OPERATORS_DEFINED
#error "alloc_counter.hpp: MPPI_TEST_ALLOC_COUNTER_DEFINE_OPERATORS included twice in one file"
#endif
#define MPPI_TEST_ALLOC_COUNTER_OPERATORS_DEFINED
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

namespace mppi_test {
namespace alloc_detail {
inline void* allocate(std::size_t n) {
  note();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
inline void* allocate_aligned(std::size_t n, std::align_val_t al) {
  note();
  const std::size_t a = static_cast<std::size_t>(al);
  const std::size_t size = ((n ? n : 1) + a - 1) / a * a;  // aligned_alloc: size a multiple of the alignment
  if (void* p = std::aligned_alloc(a, size)) return p;
  throw std::bad_alloc();
}
}  // namespace alloc_detail
}  // namespace mppi_test

void* operator new(std::size_t n) { return mppi_test::alloc_detail::allocate(n); }
void* operator new[](std::size_t n) { return mppi_test::alloc_detail::allocate(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return mppi_test::alloc_detail::allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return operator new(n, std::nothrow); }
void* operator new(std::size_t n, std::align_val_t al) { return mppi_test::alloc_detail::allocate_aligned(n, al); }
void* operator new[](std::size_t n, std::align_val_t al) { return mppi_test::alloc_detail::allocate_aligned(n, al); }
void* operator new(std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return mppi_test::alloc_detail::allocate_aligned(n, al);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  return operator new(n, al, std::nothrow);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
#endif  // MPPI_TEST_ALLOC_COUNTER_DEFINE_OPERATORS
