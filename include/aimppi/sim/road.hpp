// The road network of a scenario: lanes as centreline paths with width,
// successors and the conflict points where two paths merge or cross.
//
// Units: metres, m/s. Thread-safety: values; const access is thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "aimppi/sim/geometry.hpp"
#include "aimppi/types.hpp"

namespace aimppi::sim {

struct SimLane {
  std::int32_t id = 0;
  LaneType type = LaneType::kMain;
  double width = 3.5;         // m
  double speed_limit = 13.9;  // m/s
  Path center;                // centreline in driving direction
  std::vector<std::int32_t> successors;

  // True when any part of the box lies inside the lane corridor |d| < width/2
  // by more than `intrusion` metres (lateral awareness), within the lane's arc
  // length range extended by `s_margin`.
  bool box_intrudes(const Box& box, double intrusion = 0.0, double s_margin = 0.0) const;
};

struct Road {
  std::vector<SimLane> lanes;

  const SimLane* find(std::int32_t id) const;
  // The lane-level map handed to a planner (aimppi::Map): same ids, types,
  // widths, centrelines and successors.
  Map to_map() const;
};

enum class ConflictKind : std::uint8_t {
  kNone = 0,
  kMerge = 1,    // the paths join and then share a centreline (on-ramp)
  kCross = 2,    // the paths cross at an angle (left turn across oncoming traffic)
  kLateral = 3,  // parallel lanes: the merger may enter anywhere (adjacent-lane merge)
};

// Where path A meets path B: arc length along each, and the meeting point.
struct ConflictPoint {
  ConflictKind kind = ConflictKind::kNone;
  double s_a = 0.0;
  double s_b = 0.0;
  Point2 point;
};

// The first merge or crossing of `a` with `b` in a's driving direction:
// a merge where a's centreline first comes within `tolerance` of b's and
// stays there for the next vertex, a crossing where two segments intersect
// at more than 15 degrees. nullopt when neither exists.
std::optional<ConflictPoint> find_conflict(const Path& a, const Path& b, double tolerance = 0.05);

}  // namespace aimppi::sim
