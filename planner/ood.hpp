// Scenes outside the predictor's training ranges (docs/planner.md, "Outside
// the training ranges"): the check of one scene against the model file's
// "training_ranges", and the widened risk geometry the flagged agents get.
//
// RangeCheck keeps no per-cycle state and allocates nothing: check() writes
// into the caller's buffers. Safe to call from one thread at a time per
// object (it is const; concurrent calls on one object are fine too).
#pragma once

#include <cstdint>
#include <vector>

#include "aimppi/plan.hpp"
#include "aimppi/types.hpp"
#include "engine/model_weights.hpp"
#include "kernels/kernels.hpp"

namespace aimppi::detail {

// What check() found in one scene.
struct RangeFlags {
  std::uint32_t reasons = 0;  // OR of the scene's and every predicted agent's kOod* bits
  int agents = 0;             // predicted agents with a reason
};

class RangeCheck {
 public:
  // enabled: prediction.check_ranges. The check is active only when enabled
  // and the model file has ranges.
  void setup(const engine::TrainingRanges& ranges, bool enabled);
  bool active() const { return active_; }

  // Reasons (kOod* bits of plan.hpp) of the `count` predicted agents, scene
  // agents scene_index[j], into reasons[j]; the scene-level reasons (ego
  // speed, agent count) are set on every one of them and in the result's
  // OR even when no agent is predicted. Inactive: every reasons[j] = 0 and
  // nothing found. The scene must have passed the planner's checks (every
  // agent has a finite current pose).
  RangeFlags check(const Scene& scene, const int* scene_index, int count,
                   std::uint32_t* reasons) const;

 private:
  engine::TrainingRanges ranges_;
  bool active_ = false;
};

// The diagnostics of a checked cycle: ranges_checked, ood_agents,
// ood_reasons, out_of_distribution (any reason).
void report_ranges(const RangeCheck& check, const RangeFlags& found, Diagnostics& d);

// The geometry of an agent outside the ranges: `base` with sigma * scale,
// and, when `base` is tabulated, its own table in `table` (setup only).
// A larger sigma only lowers R / sigma, so base's domain check covers it.
kernels::RiskGeometry widened_geometry(const kernels::RiskGeometry& base, double scale,
                                       int per_sigma, std::vector<float>& table);

// The worst case of an agent outside the ranges (RiskOptions::
// ood_worst_case): it keeps its current speed and heading - it neither
// yields nor brakes, whatever the predictor says of it. The rollouts cannot
// be trusted there in their means, not only in their spread: beyond the
// speeds of the training data they have the agent answer the ego's cue as
// slower agents did (docs/planner.md). Its pose at time
// t is scored as one more, independent collision term of the agent beside
// its predicted mixture, so a flagged agent costs at least what its
// constant-velocity path costs.
//
// Sized at setup (no allocation per cycle). set() and pose_at() are for one
// thread at a time; pose_at() is const (concurrent readers are fine).
class ConstantVelocity {
 public:
  void setup(int capacity);  // predicted agents + 1 (index 0, the ego, unused)
  // Current box-centre poses and velocities, relative to origin, of the
  // `count` predicted agents a = 1..count (scene agents scene_index[a - 1]).
  void set(const Scene& scene, const int* scene_index, int count, const Point2& origin);
  // Pose of agent a after t seconds: position and heading as cos / sin.
  void pose_at(int a, double t, float* x, float* y, float* c, float* s) const;

 private:
  std::vector<double> x_, y_, vx_, vy_;
  std::vector<float> c_, s_;
};

}  // namespace aimppi::detail
