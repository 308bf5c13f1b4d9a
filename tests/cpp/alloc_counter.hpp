// alloc_counter.hpp — counts heap allocations, to prove per-frame code allocation-free.
//
// Replaces the global operator new/delete (every form: plain, array, nothrow, aligned, sized)
// with versions that count calls made while a relalt::test::AllocationScope is alive on the
// calling thread, then forward to malloc/free. Eigen's fixed-size types never allocate; dynamic
// ones would go through operator new only via std containers, so the count covers the library's
// per-frame paths.
//
// Include this header in exactly ONE source file of a test executable (replacement operator
// new may be defined only once per program); relalt_test(name) builds one source per
// executable, so `#include "alloc_counter.hpp"` at the top of that test is enough.
//
//   EXPECT_NO_ALLOCATION(estimate(uv1, uv2, K, C_cv, l));
//   { relalt::test::AllocationScope s; ...; EXPECT_EQ(s.allocations(), 0); }
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdlib>
#include <new>

// These operator new/delete forward to malloc/free on purpose; where GCC inlines both into a test
// (armhf at -O2) it warns that free() gets a pointer from operator new (-Wmismatched-new-delete).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

namespace relalt::test {

namespace detail {
inline thread_local long g_depth = 0;        // > 0 while a scope is alive on this thread
inline thread_local long g_allocations = 0;  // operator new calls counted
inline thread_local long g_deallocations = 0;

inline void* counted_alloc(std::size_t n, std::size_t align = 0) {
  if (g_depth > 0) ++g_allocations;
  if (n == 0) n = 1;
  void* p = align > alignof(std::max_align_t) ? std::aligned_alloc(align, (n + align - 1) / align * align)
                                             : std::malloc(n);
  return p;
}
/// operator new's failure: bad_alloc, or abort where exceptions are off (the estimator suite is
/// built with PX4's -fno-exceptions).
[[noreturn]] inline void out_of_memory() {
#if defined(__cpp_exceptions)
  relalt::test::detail::out_of_memory();
#else
  std::abort();
#endif
}
inline void counted_free(void* p) noexcept {
  if (g_depth > 0 && p) ++g_deallocations;
  std::free(p);
}
}  // namespace detail

/// Counts this thread's operator new/delete calls from construction to destruction (nestable).
class AllocationScope {
 public:
  AllocationScope() noexcept
      : alloc0_(detail::g_allocations), dealloc0_(detail::g_deallocations) { ++detail::g_depth; }
  ~AllocationScope() { --detail::g_depth; }
  AllocationScope(const AllocationScope&) = delete;
  AllocationScope& operator=(const AllocationScope&) = delete;
  long allocations() const noexcept { return detail::g_allocations - alloc0_; }
  long deallocations() const noexcept { return detail::g_deallocations - dealloc0_; }

 private:
  long alloc0_, dealloc0_;
};

}  // namespace relalt::test

/// Runs the statement (a block with commas is fine) and fails the test if it called operator
/// new or delete.
#define EXPECT_NO_ALLOCATION(...)                                                              \
  do {                                                                                         \
    ::relalt::test::AllocationScope relalt_alloc_scope_;                                       \
    __VA_ARGS__;                                                                               \
    EXPECT_EQ(relalt_alloc_scope_.allocations(), 0) << "operator new called by: " #__VA_ARGS__; \
    EXPECT_EQ(relalt_alloc_scope_.deallocations(), 0)                                          \
        << "operator delete called by: " #__VA_ARGS__;                                         \
  } while (0)

// ---- the replacements (one definition per program: see the header comment) ----------------
void* operator new(std::size_t n) {
  if (void* p = relalt::test::detail::counted_alloc(n)) return p;
  relalt::test::detail::out_of_memory();
}
void* operator new[](std::size_t n) {
  if (void* p = relalt::test::detail::counted_alloc(n)) return p;
  relalt::test::detail::out_of_memory();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return relalt::test::detail::counted_alloc(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return relalt::test::detail::counted_alloc(n);
}
void* operator new(std::size_t n, std::align_val_t a) {
  if (void* p = relalt::test::detail::counted_alloc(n, static_cast<std::size_t>(a))) return p;
  relalt::test::detail::out_of_memory();
}
void* operator new[](std::size_t n, std::align_val_t a) {
  if (void* p = relalt::test::detail::counted_alloc(n, static_cast<std::size_t>(a))) return p;
  relalt::test::detail::out_of_memory();
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return relalt::test::detail::counted_alloc(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return relalt::test::detail::counted_alloc(n, static_cast<std::size_t>(a));
}
void operator delete(void* p) noexcept { relalt::test::detail::counted_free(p); }
void operator delete[](void* p) noexcept { relalt::test::detail::counted_free(p); }
void operator delete(void* p, std::size_t) noexcept { relalt::test::detail::counted_free(p); }
void operator delete[](void* p, std::size_t) noexcept { relalt::test::detail::counted_free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { relalt::test::detail::counted_free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { relalt::test::detail::counted_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { relalt::test::detail::counted_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { relalt::test::detail::counted_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { relalt::test::detail::counted_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { relalt::test::detail::counted_free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  relalt::test::detail::counted_free(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  relalt::test::detail::counted_free(p);
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
