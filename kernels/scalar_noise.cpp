// Scalar reference of gaussian_noise: Random123's Philox4x32-10 directly,
// then Box-Muller in float.
#include <Random123/philox.h>

#include <cmath>
#include <numbers>

#include "kernels/scalar.hpp"

namespace aimppi::kernels::detail {

void scalar_gaussian_noise(std::uint64_t seed, std::uint64_t cycle, std::uint32_t step,
                           std::uint32_t first_sample, int n, float* z0, float* z1,
                           std::uint32_t* bits0, std::uint32_t* bits1) {
  constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;
  const r123::Philox4x32 philox;
  const r123::Philox4x32::key_type key = {
      {static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)}};
  r123::Philox4x32::ctr_type counter = {
      {step, 0u, static_cast<std::uint32_t>(cycle), static_cast<std::uint32_t>(cycle >> 32)}};
  for (int i = 0; i < n; ++i) {
    // Sample indices wrap modulo 2^32 like the SIMD lanes do.
    counter.v[1] = first_sample + static_cast<std::uint32_t>(i);
    const r123::Philox4x32::ctr_type r = philox(counter, key);
    // 24-bit uniforms convert to float exactly; u0 > 0 keeps the log finite.
    const float u0 = static_cast<float>((r.v[0] >> 8) + 1u) * 0x1p-24f;
    const float u1 = static_cast<float>(r.v[1] >> 8) * 0x1p-24f;
    const float radius = std::sqrt(-2.0f * std::log(u0));
    const float angle = kTwoPi * u1;
    z0[i] = radius * std::cos(angle);
    z1[i] = radius * std::sin(angle);
    if (bits0 != nullptr) bits0[i] = r.v[0];
    if (bits1 != nullptr) bits1[i] = r.v[1];
  }
}

}  // namespace aimppi::kernels::detail
