// Planar geometry of the simulator: polylines with arc length (Path) and
// oriented boxes with a separating-axis overlap test.
//
// Units: metres and radians, counter-clockwise from the world x axis.
// Thread-safety: all types are values; const member functions are safe to call
// from several threads.
#pragma once

#include <array>
#include <vector>

#include "aimppi/types.hpp"

namespace aimppi::sim {

// Position of a point relative to a path: arc length s along it, signed
// lateral offset d (positive to the left of the driving direction) and the
// path's heading at s.
struct Frenet {
  double s = 0.0;
  double d = 0.0;
  double heading = 0.0;
};

// A polyline in driving direction with cumulative arc length. Beyond its ends
// the path continues as straight extensions of the first/last segment, so
// point_at() and project() are defined for any s (vehicles may start behind a
// lane or run past its end without special cases).
class Path {
 public:
  Path() = default;
  // Consecutive points closer than 1e-9 m are merged. Fewer than two distinct
  // points give an empty path (length 0; every query returns defaults).
  explicit Path(std::vector<Point2> points);

  bool empty() const { return points_.size() < 2; }
  const std::vector<Point2>& points() const { return points_; }
  double length() const { return cum_.empty() ? 0.0 : cum_.back(); }

  Point2 point_at(double s) const;
  // Heading of the chord over [s - 0.5, s + 0.5] m: continuous across vertices.
  double heading_at(double s) const;
  // Nearest point (with the straight extensions at both ends).
  Frenet project(Point2 p) const;
  // Frenet coordinates back to the world: the point at s shifted by d along the normal.
  Point2 to_world(double s, double d) const;

  // A copy restricted to [s0, s1] (clamped to the path).
  Path slice(double s0, double s1) const;

 private:
  std::vector<Point2> points_;
  std::vector<double> cum_;  // cumulative arc length at each point
};

// Builders for the scenario geometry.
std::vector<Point2> line_points(Point2 a, Point2 b);
// Circular arc from heading h0 to h1 around `center`, sampled every <= step m.
// Positive (h1 - h0) turns left (counter-clockwise).
std::vector<Point2> arc_points(Point2 center, double radius, double h0, double h1,
                               double step = 0.5);
// Appends b to a, dropping b's first point when it coincides with a's last.
void append_points(std::vector<Point2>& a, const std::vector<Point2>& b);

// An oriented box: centre, heading of its length axis, full length and width.
struct Box {
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;
  double length = 4.8;
  double width = 2.0;
};

std::array<Point2, 4> box_corners(const Box& b);
// True when the boxes overlap (touching counts as overlap). Separating-axis
// test on the four edge normals.
bool boxes_overlap(const Box& a, const Box& b);
// Smallest separation along any of the four axes (> 0: apart by at least this
// much along that axis; <= 0: overlapping). A cheap lower bound of the true
// distance, used for the near-miss margin in metrics and tests.
double box_separation(const Box& a, const Box& b);

double wrap_angle(double a);  // to (-pi, pi]

}  // namespace aimppi::sim
