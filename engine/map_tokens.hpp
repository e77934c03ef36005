// Map tokens (docs/model_spec.md §3): lane centrelines cut into segments.
//
// Each centreline is resampled every 0.5 m of arc length (points at s = 0,
// 0.5, 1.0, ... <= its length; the polyline's last point is kept only when
// it falls on that grid), cut into segments of 5 m (11 points, consecutive
// segments share their boundary point); a remainder of at least 1.5 m (>= 4
// points) is one more, shorter segment. A segment keeps its first, middle
// (index (points - 1) / 2, rounded down) and last points.
//
// Units: metres, radians, in the caller's frame shifted by `origin` (the
// planner uses an ego-centred float frame).
//
// Thread-safety: pure functions; segment_*() write only into `out` and do not
// allocate.
#pragma once

#include <cstdint>
#include <span>

#include "aimppi/status.hpp"
#include "aimppi/types.hpp"

namespace aimppi::engine {

inline constexpr float kMapResample = 0.5f;      // m
inline constexpr int kMapSegmentPoints = 11;     // 5 m
inline constexpr float kMapMinRemainder = 1.5f;  // m

struct MapSegment {
  float x = 0.0f, y = 0.0f, heading = 0.0f;  // pose: first point, chord heading
  float mid_x = 0.0f, mid_y = 0.0f;          // middle point (neighbour selection)
  float features[4] = {};                    // middle, last point in the segment frame
  std::int32_t type = 0;                     // LaneType: main, ramp, turn, oncoming
};

// Builds a segment from its first, middle and last points.
MapSegment make_segment(float x0, float y0, float xm, float ym, float x1, float y1, int type);

// Segments of one polyline of n points (x[i], y[i]) appended at out[*count..];
// kOversizedInput (and nothing more written) when out runs out of room.
Status segment_polyline(const double* x, const double* y, int n, int type, double origin_x,
                        double origin_y, std::span<MapSegment> out, int* count);

// Segments of every lane of `map` (in lane order) into out; *count is set.
Status segment_map(const Map& map, double origin_x, double origin_y, std::span<MapSegment> out,
                   int* count);

}  // namespace aimppi::engine
