// Helpers shared by the SIMD kernel templates (private to aimppi_kernels).
//
// Everything here is a template on the xsimd architecture A, so each
// simd_<isa>.cpp instantiates its own copies: no inline function compiled with
// wide ISA flags is shared with baseline translation units. For the same
// reason the SIMD code avoids std:: algorithms.
//
// Lanes run over samples; tails shorter than a batch go through a stack
// buffer (the kernels' inputs may be unaligned and end anywhere).
#pragma once

#include <xsimd/xsimd.hpp>

namespace aimppi::kernels::detail {

template <class A>
using Floats = xsimd::batch<float, A>;

template <class A>
inline constexpr int kLanes = static_cast<int>(Floats<A>::size);

// Loads p[0..rem), 0 < rem <= lanes, and fills the other lanes with `fill`.
template <class A>
inline Floats<A> load_partial(const float* p, int rem, float fill) {
  alignas(64) float buf[kLanes<A>];
  for (int l = 0; l < kLanes<A>; ++l) buf[l] = l < rem ? p[l] : fill;
  return Floats<A>::load_aligned(buf);
}

template <class A>
inline void store_partial(float* p, const Floats<A>& v, int rem) {
  alignas(64) float buf[kLanes<A>];
  v.store_aligned(buf);
  for (int l = 0; l < rem; ++l) p[l] = buf[l];
}

// Full-batch loads and stores at unaligned addresses.
template <class A>
struct FullIo {
  Floats<A> load(const float* p) const { return Floats<A>::load_unaligned(p); }
  void store(float* p, const Floats<A>& v) const { v.store_unaligned(p); }
};

// Tail of `rem` lanes. Missing lanes repeat the last valid one, so they do
// not change block-wide minima and maxima and never create NaNs or infs.
template <class A>
struct TailIo {
  int rem;
  Floats<A> load(const float* p) const { return load_partial<A>(p, rem, p[rem - 1]); }
  void store(float* p, const Floats<A>& v) const { store_partial<A>(p, v, rem); }
};

// clamp with maxps/minps semantics (a NaN value becomes lo), as in
// scalar.hpp's clamp_ps: xsimd's max(a, b) and min(a, b) return b when either
// is NaN.
template <class A>
inline Floats<A> clamp(const Floats<A>& v, const Floats<A>& lo, const Floats<A>& hi) {
  return xsimd::min(xsimd::max(v, lo), hi);
}

// NaN-ignoring horizontal minimum and maximum, starting from `init`.
template <class A>
inline float reduce_min(const Floats<A>& v, float init) {
  alignas(64) float buf[kLanes<A>];
  v.store_aligned(buf);
  for (int l = 0; l < kLanes<A>; ++l) {
    if (buf[l] < init) init = buf[l];
  }
  return init;
}
template <class A>
inline float reduce_max(const Floats<A>& v, float init) {
  alignas(64) float buf[kLanes<A>];
  v.store_aligned(buf);
  for (int l = 0; l < kLanes<A>; ++l) {
    if (buf[l] > init) init = buf[l];
  }
  return init;
}

}  // namespace aimppi::kernels::detail
