// Scalar reference of polyline_distance.
#include "kernels/scalar.hpp"

namespace aimppi::kernels::detail {

void scalar_polyline_distance(const PathView& path, int lo, int hi, const float* x, const float* y,
                              int n, float* d2, float* ux, float* uy, float* s) {
  for (int i = 0; i < n; ++i) {
    const NearestPoint q = nearest_on_path(path, lo, hi, x[i], y[i]);
    d2[i] = q.d2;
    ux[i] = q.ux;
    uy[i] = q.uy;
    s[i] = q.s;
  }
}

}  // namespace aimppi::kernels::detail
