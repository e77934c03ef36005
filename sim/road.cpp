#include "aimppi/sim/road.hpp"

#include <cmath>

namespace aimppi::sim {

bool SimLane::box_intrudes(const Box& box, double intrusion, double s_margin) const {
  // Project the box onto the lane at its centre and measure its extent in the
  // lane frame: cheaper than projecting the corners and exact on straight lanes.
  const Frenet f = center.project({box.x, box.y});
  if (f.s < -s_margin || f.s > center.length() + s_margin) return false;
  const double dh = box.heading - f.heading;
  const double half_lat =
      std::abs(0.5 * box.length * std::sin(dh)) + std::abs(0.5 * box.width * std::cos(dh));
  return std::abs(f.d) - half_lat < 0.5 * width - intrusion;
}

const SimLane* Road::find(std::int32_t id) const {
  for (const auto& l : lanes) {
    if (l.id == id) return &l;
  }
  return nullptr;
}

Map Road::to_map() const {
  Map m;
  m.lanes.reserve(lanes.size());
  for (const auto& l : lanes) {
    Lane out;
    out.id = l.id;
    out.type = l.type;
    out.width = l.width;
    out.speed_limit = l.speed_limit;
    out.centerline = l.center.points();
    out.successors = l.successors;
    m.lanes.push_back(std::move(out));
  }
  return m;
}

namespace {

// Intersection of segments p0p1 and q0q1: parameters t (on p) and u (on q).
bool segment_intersection(Point2 p0, Point2 p1, Point2 q0, Point2 q1, double* t, double* u) {
  const double rx = p1.x - p0.x, ry = p1.y - p0.y;
  const double sx = q1.x - q0.x, sy = q1.y - q0.y;
  const double den = rx * sy - ry * sx;
  if (std::abs(den) < 1e-12) return false;
  const double qpx = q0.x - p0.x, qpy = q0.y - p0.y;
  *t = (qpx * sy - qpy * sx) / den;
  *u = (qpx * ry - qpy * rx) / den;
  return *t >= 0.0 && *t <= 1.0 && *u >= 0.0 && *u <= 1.0;
}

}  // namespace

std::optional<ConflictPoint> find_conflict(const Path& a, const Path& b, double tolerance) {
  if (a.empty() || b.empty()) return std::nullopt;
  const auto& pa = a.points();
  const auto& pb = b.points();
  // Walk a's vertices in order; at each segment look for a crossing first,
  // then for the start of a shared stretch.
  double s_cum = 0.0;
  for (std::size_t i = 0; i + 1 < pa.size(); ++i) {
    const double seg_len = std::hypot(pa[i + 1].x - pa[i].x, pa[i + 1].y - pa[i].y);
    double best_t = 2.0;
    ConflictPoint best;
    for (std::size_t j = 0; j + 1 < pb.size(); ++j) {
      double t = 0.0, u = 0.0;
      if (!segment_intersection(pa[i], pa[i + 1], pb[j], pb[j + 1], &t, &u)) continue;
      const double ha = std::atan2(pa[i + 1].y - pa[i].y, pa[i + 1].x - pa[i].x);
      const double hb = std::atan2(pb[j + 1].y - pb[j].y, pb[j + 1].x - pb[j].x);
      if (std::abs(wrap_angle(ha - hb)) < 15.0 * 3.14159265358979323846 / 180.0) continue;
      if (t < best_t) {
        best_t = t;
        best.kind = ConflictKind::kCross;
        best.point = {pa[i].x + t * (pa[i + 1].x - pa[i].x), pa[i].y + t * (pa[i + 1].y - pa[i].y)};
        best.s_a = s_cum + t * seg_len;
        best.s_b = b.project(best.point).s;
      }
    }
    if (best_t <= 1.0) return best;
    // Merge: the next vertex of a lies on b and so does the one after (or it
    // is the last), while this vertex does not.
    const Frenet f0 = b.project(pa[i]);
    const Frenet f1 = b.project(pa[i + 1]);
    const bool on0 = std::abs(f0.d) < tolerance && f0.s >= 0.0 && f0.s <= b.length();
    const bool on1 = std::abs(f1.d) < tolerance && f1.s >= 0.0 && f1.s <= b.length();
    if (!on0 && on1) {
      ConflictPoint c;
      c.kind = ConflictKind::kMerge;
      c.point = pa[i + 1];
      c.s_a = s_cum + seg_len;
      c.s_b = f1.s;
      return c;
    }
    if (i == 0 && on0) {
      ConflictPoint c;  // a starts on b: the merge is at a's start
      c.kind = ConflictKind::kMerge;
      c.point = pa[0];
      c.s_a = 0.0;
      c.s_b = f0.s;
      return c;
    }
    s_cum += seg_len;
  }
  return std::nullopt;
}

}  // namespace aimppi::sim
