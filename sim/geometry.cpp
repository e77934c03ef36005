#include "aimppi/sim/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace aimppi::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

double wrap_angle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

Path::Path(std::vector<Point2> points) {
  for (const auto& p : points) {
    if (!points_.empty() && std::hypot(p.x - points_.back().x, p.y - points_.back().y) < 1e-9) {
      continue;
    }
    points_.push_back(p);
  }
  if (points_.size() < 2) {
    points_.clear();
    return;
  }
  cum_.resize(points_.size());
  cum_[0] = 0.0;
  for (std::size_t i = 1; i < points_.size(); ++i) {
    cum_[i] =
        cum_[i - 1] + std::hypot(points_[i].x - points_[i - 1].x, points_[i].y - points_[i - 1].y);
  }
}

Point2 Path::point_at(double s) const {
  if (empty()) return {};
  std::size_t i;  // segment index
  if (s <= 0.0) {
    i = 0;
  } else if (s >= cum_.back()) {
    i = points_.size() - 2;
  } else {
    i = static_cast<std::size_t>(std::upper_bound(cum_.begin(), cum_.end(), s) - cum_.begin()) - 1;
  }
  const Point2& a = points_[i];
  const Point2& b = points_[i + 1];
  const double len = cum_[i + 1] - cum_[i];
  const double t = (s - cum_[i]) / len;  // may be < 0 or > 1 on the end extensions
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
}

double Path::heading_at(double s) const {
  if (empty()) return 0.0;
  const Point2 a = point_at(s - 0.5);
  const Point2 b = point_at(s + 0.5);
  return std::atan2(b.y - a.y, b.x - a.x);
}

Frenet Path::project(Point2 p) const {
  Frenet best;
  if (empty()) return best;
  double best_d2 = std::numeric_limits<double>::infinity();
  const std::size_t nseg = points_.size() - 1;
  for (std::size_t i = 0; i < nseg; ++i) {
    const Point2& a = points_[i];
    const Point2& b = points_[i + 1];
    const double ex = b.x - a.x;
    const double ey = b.y - a.y;
    const double len2 = ex * ex + ey * ey;
    double t = ((p.x - a.x) * ex + (p.y - a.y) * ey) / len2;
    if (i > 0) t = std::max(t, 0.0);
    if (i + 1 < nseg) t = std::min(t, 1.0);
    const double qx = a.x + t * ex;
    const double qy = a.y + t * ey;
    const double d2 = (p.x - qx) * (p.x - qx) + (p.y - qy) * (p.y - qy);
    if (d2 < best_d2) {
      best_d2 = d2;
      const double len = std::sqrt(len2);
      best.s = cum_[i] + t * len;
      // Sign from the cross product: positive left of the driving direction.
      best.d = (ex * (p.y - a.y) - ey * (p.x - a.x)) / len;
    }
  }
  best.heading = heading_at(best.s);
  return best;
}

Point2 Path::to_world(double s, double d) const {
  const Point2 c = point_at(s);
  const double h = heading_at(s);
  return {c.x - d * std::sin(h), c.y + d * std::cos(h)};
}

Path Path::slice(double s0, double s1) const {
  if (empty()) return {};
  s0 = std::clamp(s0, 0.0, length());
  s1 = std::clamp(s1, s0, length());
  std::vector<Point2> pts{point_at(s0)};
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (cum_[i] > s0 && cum_[i] < s1) pts.push_back(points_[i]);
  }
  pts.push_back(point_at(s1));
  return Path(std::move(pts));
}

std::vector<Point2> line_points(Point2 a, Point2 b) {
  return {a, b};
}

std::vector<Point2> arc_points(Point2 center, double radius, double h0, double h1, double step) {
  const double sweep = h1 - h0;
  const int n = std::max(2, static_cast<int>(std::ceil(std::abs(sweep) * radius / step)) + 1);
  // A left turn (sweep > 0) has its centre to the left: the radius vector
  // points from the centre at heading - pi/2; a right turn at heading + pi/2.
  const double side = sweep >= 0.0 ? -1.0 : 1.0;
  std::vector<Point2> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double h = h0 + sweep * static_cast<double>(i) / static_cast<double>(n - 1);
    const double r_dir = h + side * 0.5 * kPi;
    out.push_back({center.x + radius * std::cos(r_dir), center.y + radius * std::sin(r_dir)});
  }
  return out;
}

void append_points(std::vector<Point2>& a, const std::vector<Point2>& b) {
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (i == 0 && !a.empty() && std::hypot(b[0].x - a.back().x, b[0].y - a.back().y) < 1e-9) {
      continue;
    }
    a.push_back(b[i]);
  }
}

std::array<Point2, 4> box_corners(const Box& b) {
  const double c = std::cos(b.heading);
  const double s = std::sin(b.heading);
  const double hl = 0.5 * b.length;
  const double hw = 0.5 * b.width;
  return {Point2{b.x + c * hl - s * hw, b.y + s * hl + c * hw},
          Point2{b.x - c * hl - s * hw, b.y - s * hl + c * hw},
          Point2{b.x - c * hl + s * hw, b.y - s * hl - c * hw},
          Point2{b.x + c * hl + s * hw, b.y + s * hl - c * hw}};
}

double box_separation(const Box& a, const Box& b) {
  const auto ca = box_corners(a);
  const auto cb = box_corners(b);
  double best = -std::numeric_limits<double>::infinity();
  const double axes[4] = {a.heading, a.heading + 0.5 * kPi, b.heading, b.heading + 0.5 * kPi};
  for (double ang : axes) {
    const double ax = std::cos(ang);
    const double ay = std::sin(ang);
    double amin = std::numeric_limits<double>::infinity(), amax = -amin;
    double bmin = amin, bmax = -amin;
    for (const auto& p : ca) {
      const double v = p.x * ax + p.y * ay;
      amin = std::min(amin, v);
      amax = std::max(amax, v);
    }
    for (const auto& p : cb) {
      const double v = p.x * ax + p.y * ay;
      bmin = std::min(bmin, v);
      bmax = std::max(bmax, v);
    }
    best = std::max(best, std::max(bmin - amax, amin - bmax));
  }
  return best;
}

bool boxes_overlap(const Box& a, const Box& b) {
  return box_separation(a, b) <= 0.0;
}

}  // namespace aimppi::sim
