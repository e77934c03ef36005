#include "engine/map_tokens.hpp"

#include <cmath>

namespace aimppi::engine {

MapSegment make_segment(float x0, float y0, float xm, float ym, float x1, float y1, int type) {
  MapSegment s;
  s.x = x0;
  s.y = y0;
  s.heading = std::atan2(y1 - y0, x1 - x0);
  s.mid_x = xm;
  s.mid_y = ym;
  const float c = std::cos(s.heading), sn = std::sin(s.heading);
  const float px[2] = {xm - x0, x1 - x0}, py[2] = {ym - y0, y1 - y0};
  for (int i = 0; i < 2; ++i) {
    s.features[2 * i] = c * px[i] + sn * py[i];
    s.features[2 * i + 1] = -sn * px[i] + c * py[i];
  }
  s.type = type;
  return s;
}

namespace {

// Walks a polyline and yields the point at arc length s for increasing s.
class Resampler {
 public:
  Resampler(const double* x, const double* y, int n) : x_(x), y_(y), n_(n) {}
  // Point at arc length s (s non-decreasing between calls, s <= length).
  void at(double s, double* px, double* py) {
    while (seg_ + 1 < n_ - 1 && s > s0_ + len(seg_)) {
      s0_ += len(seg_);
      ++seg_;
    }
    const double l = len(seg_);
    const double u = l > 0.0 ? std::fmin(1.0, std::fmax(0.0, (s - s0_) / l)) : 0.0;
    *px = x_[seg_] + u * (x_[seg_ + 1] - x_[seg_]);
    *py = y_[seg_] + u * (y_[seg_ + 1] - y_[seg_]);
  }

 private:
  double len(int i) const { return std::hypot(x_[i + 1] - x_[i], y_[i + 1] - y_[i]); }
  const double *x_, *y_;
  int n_;
  int seg_ = 0;
  double s0_ = 0.0;
};

}  // namespace

Status segment_polyline(const double* x, const double* y, int n, int type, double origin_x,
                        double origin_y, std::span<MapSegment> out, int* count) {
  if (type < 0 || type > 3) {
    return Status::format(StatusCode::kInvalidInput, "map lane type %d: must be in [0, 3]", type);
  }
  if (n < 2) return Status::ok();
  double length = 0.0;
  for (int i = 0; i + 1 < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || !std::isfinite(x[i + 1]) ||
        !std::isfinite(y[i + 1])) {
      return Status(StatusCode::kInvalidInput, "map lane centreline has a non-finite point");
    }
    length += std::hypot(x[i + 1] - x[i], y[i + 1] - y[i]);
  }
  // Resampled points 0 .. last, spaced 0.5 m (a tiny slack keeps an end that
  // lies on the grid up to rounding).
  const int last = static_cast<int>(std::floor(length / kMapResample + 1e-9));
  const int per = kMapSegmentPoints - 1;
  const int full = last / per;
  const int rest = last - full * per;  // intervals after the full segments
  const bool extra = rest * kMapResample >= kMapMinRemainder - 1e-6f;
  const int segments = full + (extra ? 1 : 0);
  if (*count + segments > static_cast<int>(out.size())) {
    return Status::format(StatusCode::kOversizedInput,
                          "map: more than %zu segments (capacity sized at setup)", out.size());
  }
  Resampler r(x, y, n);
  for (int s = 0; s < segments; ++s) {
    const int i0 = s * per;
    const int i1 = s < full ? i0 + per : last;
    const int im = i0 + (i1 - i0) / 2;
    double p[3][2];
    const int idx[3] = {i0, im, i1};
    for (int k = 0; k < 3; ++k)
      r.at(idx[k] * static_cast<double>(kMapResample), &p[k][0], &p[k][1]);
    out[(*count)++] = make_segment(
        static_cast<float>(p[0][0] - origin_x), static_cast<float>(p[0][1] - origin_y),
        static_cast<float>(p[1][0] - origin_x), static_cast<float>(p[1][1] - origin_y),
        static_cast<float>(p[2][0] - origin_x), static_cast<float>(p[2][1] - origin_y), type);
  }
  return Status::ok();
}

Status segment_map(const Map& map, double origin_x, double origin_y, std::span<MapSegment> out,
                   int* count) {
  *count = 0;
  constexpr int kMaxPoints = 4096;
  double xs[kMaxPoints], ys[kMaxPoints];
  for (const Lane& lane : map.lanes) {
    const int n = static_cast<int>(lane.centerline.size());
    if (n > kMaxPoints) {
      return Status::format(StatusCode::kOversizedInput,
                            "map lane %d: %d centreline points, at most %d", lane.id, n,
                            kMaxPoints);
    }
    for (int i = 0; i < n; ++i) {
      xs[i] = lane.centerline[i].x;
      ys[i] = lane.centerline[i].y;
    }
    if (Status s = segment_polyline(xs, ys, n, static_cast<int>(lane.type), origin_x, origin_y, out,
                                    count);
        !s) {
      return s;
    }
  }
  return Status::ok();
}

}  // namespace aimppi::engine
