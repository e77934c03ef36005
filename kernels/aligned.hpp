// 64-byte aligned storage for the structure-of-arrays buffers of the kernels,
// the engine and the planner.
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace aimppi::detail {

template <typename T>
struct AlignedAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  AlignedAllocator() = default;
  template <typename U>
  AlignedAllocator(const AlignedAllocator<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t) { ::operator delete(p, kAlign); }
  template <typename U>
  bool operator==(const AlignedAllocator<U>&) const {
    return true;
  }
};

template <typename T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

// Rounds n up to a multiple of 16 floats (one AVX-512 register, 64 bytes).
inline int round_up16(int n) {
  return (n + 15) / 16 * 16;
}

}  // namespace aimppi::detail
