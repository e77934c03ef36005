// Scalar reference of disk_probability: the probability that an isotropic
// Gaussian position with mean at distance a (in units of sigma) from a disk's
// centre lies inside the disk of radius b (units of sigma),
//   P = 1 - Q1(a, b) = int_0^b x exp(-(x^2 + a^2)/2) I0(a x) dx
//     = int_0^b x exp(-(x - a)^2 / 2) S(a x) dx,   S(t) = exp(-t) I0(t).
// The integrand is a Gaussian bump of unit width times a smooth factor, so
// it is integrated by 20-point Gauss-Legendre over [0, b] cut to
// [a - 6.5, a + 6.5] (outside, the integrand is below exp(-21)). S is a
// Chebyshev fit (kernels/disk_tables.hpp). Computed in double here; the SIMD
// variants compute the same in float.
#include <cmath>

#include "kernels/disk_tables.hpp"
#include "kernels/scalar.hpp"

namespace aimppi::kernels::detail {

namespace {

template <int N>
double clenshaw(const float (&c)[N], double x) {
  double b1 = 0.0, b2 = 0.0;
  for (int k = N - 1; k >= 1; --k) {
    const double b0 = 2.0 * x * b1 - b2 + c[k];
    b2 = b1;
    b1 = b0;
  }
  return x * b1 - b2 + c[0];
}

double scaled_i0(double t) {
  if (t <= 8.0) return clenshaw(kScaledI0Low, t / 4.0 - 1.0);
  return clenshaw(kScaledI0High, 16.0 / t - 1.0) / std::sqrt(t);
}

}  // namespace

double disk_probability_reference(double a, double b) {
  if (!(a == a) || !(b == b)) return NAN;
  a = std::fabs(a);
  if (b <= 0.0) return 0.0;
  return disk_probability_gap(a, b - a);
}

// The window's upper end is the gap b - a itself, so a gap formed without
// cancellation (from R - d) keeps its precision at any a.
double disk_probability_gap(double a, double gap) {
  if (!(a == a) || !(gap == gap)) return NAN;
  a = std::fabs(a);
  // Window in u = x - a: [max(-6.5, -a), min(b - a, 6.5)].
  const double lo = -a > -kDiskHalfWidth ? -a : -kDiskHalfWidth;
  const double hi = gap < kDiskHalfWidth ? gap : kDiskHalfWidth;
  if (hi <= lo) return 0.0;
  const double half = 0.5 * (hi - lo), mid = 0.5 * (hi + lo);
  double sum = 0.0;
  for (int j = 0; j < kDiskNodes; ++j) {
    const double u = mid + half * kDiskGlNodes[j];
    const double x = a + u;
    sum += kDiskGlWeights[j] * x * std::exp(-0.5 * u * u) * scaled_i0(a * x);
  }
  const double p = half * sum;
  return p < 0.0 ? 0.0 : (p > 1.0 ? 1.0 : p);
}

void scalar_disk_probability(const float* a, const float* b, int n, float* p) {
  for (int i = 0; i < n; ++i) p[i] = static_cast<float>(disk_probability_reference(a[i], b[i]));
}

}  // namespace aimppi::kernels::detail
