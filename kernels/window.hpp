// The segment window of tracking_cost, shared by every variant.
//
// Defined out of line in scalar_tracking.cpp (compiled for the baseline ISA)
// so that the SIMD translation units, built with wider ISA flags, never emit
// a copy of it that the linker could pick for baseline callers.
#pragma once

#include "kernels/kernels.hpp"

namespace aimppi::kernels::detail {

struct SegmentWindow {
  int lo;  // first segment searched
  int hi;  // one past the last
};

// The window of kernels.hpp from the previous step's least and largest arc
// lengths (m):
//   lo = floor(s_min / resolution) - window_back,
//   hi = floor(s_max / resolution) + window_ahead + 1, clipped to [0, segments].
// Degenerate cases (all samples beyond the path end, NaN arc lengths, which
// the NaN-ignoring min/max report as s_min = +inf, s_max = -inf) are widened
// to one segment, lo = min(lo, segments - 1), hi = max(hi, lo + 1), since
// polyline search needs lo < hi. Requires segments >= 1.
SegmentWindow tracking_window(const TrackingParams& p, int segments, float s_min, float s_max);

}  // namespace aimppi::kernels::detail
