// SIMD gaussian_noise: Philox4x32-10 vectorised over samples, bit-identical to
// Random123, then Box-Muller with xsimd's log, sqrt and sincos.
//
// Each 32-bit lane holds one sample's counter word. The 32x32 -> 64-bit
// products of a Philox round are formed on the 64-bit view of the registers:
// pmuludq multiplies the low halves (even 32-bit lanes), and the odd lanes
// are shifted down first; the hi and lo words are then interleaved back.
#pragma once

#include <cstdint>
#include <numbers>
#include <type_traits>

#include "kernels/kernels.hpp"
#include "kernels/simd_common.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace aimppi::kernels::detail {

template <class A>
using U32s = xsimd::batch<std::uint32_t, A>;
template <class A>
using U64s = xsimd::batch<std::uint64_t, A>;

// Low 32 bits of each 64-bit lane of a times those of b, as 64-bit products.
template <class A>
inline U64s<A> mul_low32(const U64s<A>& a, const U64s<A>& b) {
#if defined(__x86_64__) || defined(__i386__)
  if constexpr (std::is_base_of_v<xsimd::avx512f, A>) {
    return U64s<A>(_mm512_mul_epu32(a, b));
  } else if constexpr (std::is_base_of_v<xsimd::avx2, A>) {
    return U64s<A>(_mm256_mul_epu32(a, b));
  } else if constexpr (std::is_base_of_v<xsimd::sse2, A>) {
    return U64s<A>(_mm_mul_epu32(a, b));
  } else
#endif
  {
    const U64s<A> low(0xffffffffull);
    return (a & low) * (b & low);
  }
}

// hi:lo = m * x per 32-bit lane.
template <class A>
inline void mulhilo(std::uint32_t m, const U32s<A>& x, U32s<A>& hi, U32s<A>& lo) {
  const U64s<A> x64 = xsimd::bitwise_cast<U64s<A>>(x);
  const U64s<A> mm(m);
  const U64s<A> even = mul_low32<A>(x64, mm);
  const U64s<A> odd = mul_low32<A>(x64 >> 32, mm);
  const U64s<A> low(0xffffffffull);
  const U64s<A> high(0xffffffff00000000ull);
  lo = xsimd::bitwise_cast<U32s<A>>((even & low) | (odd << 32));
  hi = xsimd::bitwise_cast<U32s<A>>((even >> 32) | (odd & high));
}

// flatten: xsimd's sincos otherwise calls its range reduction
// (trigo_reducer) out of line, the batches passed through memory.
template <class A>
[[gnu::flatten]] void simd_gaussian_noise(std::uint64_t seed, std::uint64_t cycle,
                                          std::uint32_t step, std::uint32_t first_sample, int n,
                                          float* z0, float* z1, std::uint32_t* bits0,
                                          std::uint32_t* bits1) {
  using F = Floats<A>;
  using U = U32s<A>;
  using I = xsimd::batch<std::int32_t, A>;
  constexpr int kW = kLanes<A>;
  static_assert(static_cast<int>(U::size) == kW);
  // Random123's constants (philox.h: PHILOX_M4x32_*, PHILOX_W32_*).
  constexpr std::uint32_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;
  constexpr std::uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;
  constexpr int kRounds = 10;
  constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;

  std::uint32_t key0[kRounds], key1[kRounds];
  key0[0] = static_cast<std::uint32_t>(seed);
  key1[0] = static_cast<std::uint32_t>(seed >> 32);
  for (int r = 1; r < kRounds; ++r) {
    key0[r] = key0[r - 1] + kW0;
    key1[r] = key1[r - 1] + kW1;
  }
  alignas(64) std::uint32_t lane_index[kW];
  for (int l = 0; l < kW; ++l) lane_index[l] = static_cast<std::uint32_t>(l);
  const U lanes = U::load_aligned(lane_index);
  const U counter0(step);
  const U counter2(static_cast<std::uint32_t>(cycle));
  const U counter3(static_cast<std::uint32_t>(cycle >> 32));

  for (int i0 = 0; i0 < n; i0 += kW) {
    U c0 = counter0;
    U c1 = U(first_sample + static_cast<std::uint32_t>(i0)) + lanes;  // wraps like scalar
    U c2 = counter2;
    U c3 = counter3;
    for (int r = 0; r < kRounds; ++r) {
      U hi0, lo0, hi1, lo1;
      mulhilo<A>(kM0, c0, hi0, lo0);
      mulhilo<A>(kM1, c2, hi1, lo1);
      c0 = hi1 ^ c1 ^ U(key0[r]);
      c1 = lo1;
      c2 = hi0 ^ c3 ^ U(key1[r]);
      c3 = lo0;
    }
    // c0, c1 are the outputs r0, r1. The 24-bit values fit int32, whose
    // conversion to float is a single exact instruction.
    const F u0 = xsimd::to_float(xsimd::bitwise_cast<I>((c0 >> 8) + U(1u))) * F(0x1p-24f);
    const F u1 = xsimd::to_float(xsimd::bitwise_cast<I>(c1 >> 8)) * F(0x1p-24f);
    const F radius = xsimd::sqrt(F(-2.0f) * xsimd::log(u0));
    const auto [sin_a, cos_a] = xsimd::sincos(F(kTwoPi) * u1);
    const F out0 = radius * cos_a;
    const F out1 = radius * sin_a;
    if (i0 + kW <= n) {
      out0.store_unaligned(z0 + i0);
      out1.store_unaligned(z1 + i0);
      if (bits0 != nullptr) c0.store_unaligned(bits0 + i0);
      if (bits1 != nullptr) c1.store_unaligned(bits1 + i0);
    } else {
      // Tail: the extra lanes were computed for counters past n and dropped.
      const int rem = n - i0;
      store_partial<A>(z0 + i0, out0, rem);
      store_partial<A>(z1 + i0, out1, rem);
      alignas(64) std::uint32_t b0[kW], b1[kW];
      c0.store_aligned(b0);
      c1.store_aligned(b1);
      for (int l = 0; l < rem; ++l) {
        if (bits0 != nullptr) bits0[i0 + l] = b0[l];
        if (bits1 != nullptr) bits1[i0 + l] = b1[l];
      }
    }
  }
}

}  // namespace aimppi::kernels::detail
