// Shared helpers of the kernel tests: a portable seeded generator, buffers
// with a chosen misalignment and guard cells, and the variant list.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "kernels/kernels.hpp"

namespace aimppi::kernels::testing {

// std::mt19937's output sequence is fixed by the standard; std::*_distribution
// are not, so uniforms are made here from the raw 32-bit words.
class TestRng {
 public:
  explicit TestRng(std::uint32_t seed) : engine_(seed) {}
  std::uint32_t bits() { return static_cast<std::uint32_t>(engine_()); }
  float uniform01() { return static_cast<float>(bits() >> 8) * 0x1p-24f; }  // [0, 1)
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform01(); }
  int index(int n) { return static_cast<int>(bits() % static_cast<std::uint32_t>(n)); }

 private:
  std::mt19937 engine_;
};

inline constexpr int kSizes[] = {0, 1, 3, 7, 8, 9, 15, 16, 17, 31, 33, 127, 1000};

// n usable floats starting `offset` floats past a 64-byte boundary, followed
// by guard cells holding a sentinel so that writes past n are detected.
template <class T = float>
class Buffer {
 public:
  static constexpr int kGuard = 32;
  explicit Buffer(int n, int offset = 0, T fill = T{})
      : storage_(static_cast<std::size_t>(n + offset + kGuard) + 64 / sizeof(T)),
        n_(n),
        offset_(offset) {
    auto base = reinterpret_cast<std::uintptr_t>(storage_.data());
    base = (base + 63) & ~std::uintptr_t{63};
    data_ = reinterpret_cast<T*>(base) + offset;
    for (int i = 0; i < n; ++i) data_[i] = fill;
    for (int g = 0; g < kGuard; ++g) std::memcpy(&data_[n + g], &kSentinel, sizeof(T));
  }
  // Copies keep the contents and the misalignment (not the address).
  Buffer(const Buffer& other) : Buffer(other.n_, other.offset_) {
    std::memcpy(data_, other.data_, sizeof(T) * static_cast<std::size_t>(n_ + kGuard));
  }
  Buffer& operator=(const Buffer&) = delete;
  T* data() { return data_; }
  const T* data() const { return data_; }
  T& operator[](int i) { return data_[i]; }
  const T& operator[](int i) const { return data_[i]; }
  int size() const { return n_; }
  bool guard_intact() const {
    for (int g = 0; g < kGuard; ++g) {
      if (std::memcmp(&data_[n_ + g], &kSentinel, sizeof(T)) != 0) return false;
    }
    return true;
  }

 private:
  static constexpr T kSentinel = static_cast<T>(0x7ead);
  std::vector<T> storage_;
  T* data_ = nullptr;
  int n_ = 0;
  int offset_ = 0;
};

// The SIMD variants usable on this machine (may be empty).
inline std::vector<const KernelTable*> simd_variants() {
  std::vector<const KernelTable*> out;
  for (const KernelTable* t : usable_kernels()) {
    if (std::strcmp(t->isa, "scalar") != 0) out.push_back(t);
  }
  return out;
}

// A polyline as kernels::PathView wants it, built segment by segment.
struct TestPath {
  std::vector<float> px, py, ux, uy, len, s0;
  void add_segment(float x0, float y0, float x1, float y1) {
    const float dx = x1 - x0, dy = y1 - y0;
    const float l = std::hypot(dx, dy);
    s0.push_back(len.empty() ? 0.0f : s0.back() + len.back());
    px.push_back(x0);
    py.push_back(y0);
    ux.push_back(dx / l);
    uy.push_back(dy / l);
    len.push_back(l);
  }
  // Edge (x0, y0) -> (x1, y1) split into `pieces` equal segments.
  void add_edge(float x0, float y0, float x1, float y1, int pieces) {
    auto at = [&](double a, double b, int p) {
      return static_cast<float>(a + (b - a) * p / pieces);
    };
    for (int p = 0; p < pieces; ++p) {
      add_segment(at(x0, x1, p), at(y0, y1, p), at(x0, x1, p + 1), at(y0, y1, p + 1));
    }
  }
  PathView view() const {
    return {px.data(),
            py.data(),
            ux.data(),
            uy.data(),
            len.data(),
            s0.data(),
            static_cast<int>(px.size())};
  }
};

// A smooth winding road from the origin heading along +x, 1 m segments.
inline TestPath curved_path(int segments) {
  TestPath path;
  double x = 0.0, y = 0.0;
  for (int j = 0; j < segments; ++j) {
    const double theta = 0.4 * std::sin(j / 15.0) + j / 80.0;
    const double nx = x + std::cos(theta), ny = y + std::sin(theta);
    path.add_segment(static_cast<float>(x), static_cast<float>(y), static_cast<float>(nx),
                     static_cast<float>(ny));
    x = nx;
    y = ny;
  }
  return path;
}

inline bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof(float)) == 0;
}

}  // namespace aimppi::kernels::testing
