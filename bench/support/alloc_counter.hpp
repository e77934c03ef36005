// Counts every heap allocation of the process for the zero-allocation tests.
//
// Include from exactly one translation unit of a test executable: it
// interposes the C allocation functions (glibc exposes the real ones as
// __libc_*), so operator new, the standard library, Eigen and oneTBB are all
// counted. Counting is off under AddressSanitizer and ThreadSanitizer, which
// interpose the same functions; AIMPPI_COUNTING says which case applies.
#pragma once

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define AIMPPI_COUNTING 0
#else
#define AIMPPI_COUNTING 1
#endif

namespace aimppi::testing {

inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_allocations{0};

inline void count_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1);
    // Debugging aid: AIMPPI_TRAP_ALLOC=1 under gdb stops at the allocation.
    if (std::getenv("AIMPPI_TRAP_ALLOC") != nullptr) __builtin_trap();
  }
}

}  // namespace aimppi::testing

#if AIMPPI_COUNTING
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);

void* malloc(size_t n) {
  aimppi::testing::count_allocation();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  aimppi::testing::count_allocation();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  aimppi::testing::count_allocation();
  return __libc_realloc(p, n);
}
void free(void* p) {
  __libc_free(p);
}
void* memalign(size_t a, size_t n) {
  aimppi::testing::count_allocation();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  aimppi::testing::count_allocation();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  aimppi::testing::count_allocation();
  *out = __libc_memalign(a, n);
  return *out ? 0 : ENOMEM;
}
}
#endif
