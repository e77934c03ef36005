#include "planner/route.hpp"

#include <algorithm>
#include <cmath>

namespace aimppi::detail {

void RoutePath::setup(int capacity) {
  capacity_ = capacity;
  for (auto* v : {&px_, &py_, &ux_, &uy_, &len_, &s0_}) v->assign(capacity, 0.0f);
  cum_.assign(capacity, 0.0);
}

kernels::PathView RoutePath::view() const {
  return {px_.data(), py_.data(), ux_.data(), uy_.data(), len_.data(), s0_.data(), segments_};
}

Status RoutePath::build(const Route& route, const Point2& origin, double behind, double ahead,
                        double resolution) {
  const auto& pts = route.path;
  if (pts.size() < 2) {
    return Status::format(StatusCode::kEmptyInput,
                          "route.path has %d points: at least 2 are needed",
                          static_cast<int>(pts.size()));
  }
  if (static_cast<int>(pts.size()) > capacity_) {
    return Status::format(StatusCode::kOversizedInput,
                          "route.path has %d points: capacity is %d (execution.max_route_points)",
                          static_cast<int>(pts.size()), capacity_);
  }
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!std::isfinite(pts[i].x) || !std::isfinite(pts[i].y)) {
      return Status::format(StatusCode::kInvalidInput, "route.path[%d] is not finite",
                            static_cast<int>(i));
    }
  }
  // Cumulative arc length of the input polyline and the ego's projection
  // (global nearest point: routes are assumed not to loop back on themselves).
  const std::size_t n = pts.size();
  cum_[0] = 0.0;
  double best_d2 = INFINITY, ego_s = 0.0;
  for (std::size_t j = 0; j + 1 < n; ++j) {
    const double dx = pts[j + 1].x - pts[j].x, dy = pts[j + 1].y - pts[j].y;
    const double len = std::hypot(dx, dy);
    cum_[j + 1] = cum_[j] + len;
    if (len <= 1e-9) continue;
    double t = ((origin.x - pts[j].x) * dx + (origin.y - pts[j].y) * dy) / (len * len);
    t = std::clamp(t, 0.0, 1.0);
    const double ex = pts[j].x + t * dx - origin.x, ey = pts[j].y + t * dy - origin.y;
    const double d2 = ex * ex + ey * ey;
    if (d2 < best_d2) {
      best_d2 = d2;
      ego_s = cum_[j] + t * len;
    }
  }
  const double total = cum_[n - 1];
  if (total <= 1e-6) {
    return Status(StatusCode::kInvalidInput, "route.path has zero length");
  }
  // Also project past the end, onto the straight extension, if that is closer.
  {
    std::size_t j = n - 2;
    while (j > 0 && cum_[j + 1] - cum_[j] <= 1e-9) --j;
    const double dx = pts[j + 1].x - pts[j].x, dy = pts[j + 1].y - pts[j].y;
    const double len = std::hypot(dx, dy);
    const double t = ((origin.x - pts[n - 1].x) * dx + (origin.y - pts[n - 1].y) * dy) / len;
    if (t > 0.0) {
      const double ex = pts[n - 1].x + t * dx / len - origin.x;
      const double ey = pts[n - 1].y + t * dy / len - origin.y;
      if (ex * ex + ey * ey < best_d2) ego_s = total + t;
    }
  }

  const double s_begin = std::max(0.0, ego_s - behind);
  const double s_end = ego_s + ahead;
  const int points = static_cast<int>(std::ceil((s_end - s_begin) / resolution)) + 1;
  if (points > capacity_) {
    return Status::format(StatusCode::kOversizedInput,
                          "resampled route needs %d points: capacity is %d "
                          "(execution.max_route_points)",
                          points, capacity_);
  }
  // Resample: walk the polyline once, interpolating at s_begin + i * resolution.
  std::size_t seg = 0;
  for (int i = 0; i < points; ++i) {
    const double s = s_begin + i * resolution;
    double x, y;
    if (s >= total) {
      std::size_t j = n - 2;
      while (j > 0 && cum_[j + 1] - cum_[j] <= 1e-9) --j;
      const double dx = pts[j + 1].x - pts[j].x, dy = pts[j + 1].y - pts[j].y;
      const double len = std::hypot(dx, dy);
      x = pts[n - 1].x + (s - total) * dx / len;
      y = pts[n - 1].y + (s - total) * dy / len;
    } else {
      while (seg + 2 < n && cum_[seg + 1] < s) ++seg;
      const double len = cum_[seg + 1] - cum_[seg];
      const double t = len > 1e-9 ? (s - cum_[seg]) / len : 0.0;
      x = pts[seg].x + t * (pts[seg + 1].x - pts[seg].x);
      y = pts[seg].y + t * (pts[seg + 1].y - pts[seg].y);
    }
    px_[i] = static_cast<float>(x - origin.x);
    py_[i] = static_cast<float>(y - origin.y);
  }
  segments_ = points - 1;
  for (int j = 0; j < segments_; ++j) {
    const float dx = px_[j + 1] - px_[j], dy = py_[j + 1] - py_[j];
    float len = std::sqrt(dx * dx + dy * dy);
    if (len < 1e-6f) len = 1e-6f;
    ux_[j] = dx / len;
    uy_[j] = dy / len;
    len_[j] = len;
    s0_[j] = static_cast<float>(j * resolution);
  }
  resolution_ = resolution;
  ego_s_ = ego_s - s_begin;
  return Status::ok();
}

}  // namespace aimppi::detail
