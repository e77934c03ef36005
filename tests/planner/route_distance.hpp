// Distance (m) from (x, y) to a polyline, in double: the tests' own measure
// of how far an ego is from its route, independent of the planner's kernels.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "aimppi/types.hpp"

namespace aimppi::testing {

inline double distance_to(const std::vector<Point2>& pts, double x, double y) {
  double best = INFINITY;
  for (std::size_t j = 0; j + 1 < pts.size(); ++j) {
    const double dx = pts[j + 1].x - pts[j].x, dy = pts[j + 1].y - pts[j].y;
    const double t =
        std::clamp(((x - pts[j].x) * dx + (y - pts[j].y) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
    best = std::min(best, std::hypot(pts[j].x + t * dx - x, pts[j].y + t * dy - y));
  }
  return best;
}

}  // namespace aimppi::testing
