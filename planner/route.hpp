// The reference path of one cycle: the route cropped around the ego,
// extended straight beyond its end, resampled at a fixed spacing and stored
// as kernel-ready segments in the ego-centred frame.
//
// Frame: positions are relative to `origin` (the ego position at the start
// of the cycle) so that float arithmetic keeps millimetre precision far
// from the world origin.
#pragma once

#include "aimppi/status.hpp"
#include "aimppi/types.hpp"
#include "kernels/aligned.hpp"
#include "kernels/kernels.hpp"

namespace aimppi::detail {

class RoutePath {
 public:
  // capacity: maximal number of resampled points (segments + 1).
  void setup(int capacity);

  // Builds the segments for an ego at (x, y) in world coordinates. `behind`
  // and `ahead` (m) bound the kept arc length around the ego's projection;
  // beyond the route's last point the path continues straight. Fails on an
  // empty or non-finite route, or when the resampled path exceeds capacity.
  Status build(const Route& route, const Point2& origin, double behind, double ahead,
               double resolution);

  kernels::PathView view() const;
  double resolution() const { return resolution_; }
  // Arc length (in the resampled path's coordinate) of the ego's projection.
  double ego_s() const { return ego_s_; }
  int segments() const { return segments_; }

 private:
  int capacity_ = 0;
  int segments_ = 0;
  double resolution_ = 1.0;
  double ego_s_ = 0.0;
  AlignedVector<float> px_, py_, ux_, uy_, len_, s0_;
  AlignedVector<double> cum_;  // cumulative arc length of the input route
};

}  // namespace aimppi::detail
