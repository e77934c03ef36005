// The sampling core of one MPPI planning cycle, split into stages that the
// flow graph (graph/cycle_graph.hpp) schedules beside the interaction stage
// (planner/interaction.hpp), which it knows nothing of:
//
//   prepare(scene)        serial: validate the scene, build the reference
//                         path, fix the ego-centred frame (origin()); when
//                         the ego has been stopped off its path's heading
//                         for mppi.recovery_delay, the last
//                         mppi.recovery_fraction of the samples are drawn
//                         around a path-following plan (recovery.hpp).
//   draw_stop_samples()   optional, after prepare(): this cycle, the last
//                         mppi.ood_stop_fraction of the samples are drawn
//                         around a stop instead of the warm start (and the
//                         recovery samples, if any, just before them).
//   run_chunk(c)          parallel over chunks of samples: Philox noise,
//                         perturb the warm start, clamp, roll out,
//                         path-tracking cost. view() then reads the samples.
//   finalize(plan, risk)  serial: the risk row (one cost per sample, or
//                         none) added to the tracking costs, importance
//                         weights, weighted update, the plan's trajectory
//                         and cost breakdown, shifted warm start.
//
// Every buffer is sized in setup(); the stages allocate nothing. Chunks write
// disjoint sample ranges and every reduction runs serially in a fixed order,
// so results do not depend on which thread ran which chunk.
#pragma once

#include <cstdint>

#include "aimppi/options.hpp"
#include "aimppi/plan.hpp"
#include "aimppi/types.hpp"
#include "kernels/aligned.hpp"
#include "kernels/kernels.hpp"
#include "planner/route.hpp"
#include "planner/sample_view.hpp"

namespace aimppi::detail {

class MppiCore {
 public:
  // options must be valid (checked by the caller).
  void setup(const PlannerOptions& options, const kernels::KernelTable& kernels);
  int stride() const { return stride_; }

  int chunk_count() const { return chunks_; }
  const kernels::KernelTable& kernels() const { return *kernels_; }

  Status prepare(const Scene& scene);
  // The ego's position in the world frame: the origin of this cycle's frame.
  Point2 origin() const { return {ego_.x, ego_.y}; }
  void draw_stop_samples();
  void run_chunk(int chunk);
  SampleView view() const;
  // risk: a cost per sample (samples() values) added to the path-tracking
  // cost, or null (path tracking only).
  void finalize(Plan& plan, const float* risk = nullptr);
  ChosenPath chosen() const { return {bx_.data(), by_.data(), bh_.data()}; }
  const float* weights() const { return weights_.data(); }

  // Forgets the warm start, the last applied control and how long the ego
  // has been stopped.
  void reset();
  std::uint64_t cycle() const { return cycle_; }

  // Replaces the warm start (steps values each).
  void set_warm_start(const float* accel, const float* steering_rate);

  // Read access to the last cycle, for tests and diagnostics.
  float warm_start_accel(int k) const { return nominal_accel_[k]; }
  float warm_start_steering_rate(int k) const { return nominal_steering_rate_[k]; }
  float sample_accel(int k, int i) const {
    return accel_[static_cast<std::size_t>(k) * stride_ + i];
  }
  float sample_steering_rate(int k, int i) const {
    return steering_rate_[static_cast<std::size_t>(k) * stride_ + i];
  }
  float sample_cost(int i) const { return total_[i]; }
  float sample_weight(int i) const { return weights_[i]; }
  int samples() const { return samples_; }
  int steps() const { return steps_; }

 private:
  float* row(AlignedVector<float>& v, int k) {
    return v.data() + static_cast<std::size_t>(k) * stride_;
  }
  kernels::TrackingParams tracking_params() const;
  kernels::WeightsSummary compute_weights();
  // scene time (s): the gate needs the stop to have lasted mppi.recovery_delay.
  void draw_recovery_samples(double time);

  PlannerOptions opt_;
  const kernels::KernelTable* kernels_ = nullptr;
  kernels::BicycleParams bike_;
  int samples_ = 0, steps_ = 0, stride_ = 0, chunk_ = 0, chunks_ = 0;

  // Warm start (nominal control sequence) and last applied control.
  AlignedVector<float> nominal_accel_, nominal_steering_rate_;
  // The stop some samples are drawn around (MppiOptions::ood_stop_fraction):
  // samples [stop_first_, samples_) this cycle, none when stop_first_ = samples_.
  AlignedVector<float> stop_accel_;
  int stop_first_ = 0;
  // The path-following plan some samples are drawn around when the ego is
  // stopped off its path's heading (MppiOptions::recovery_*): samples
  // [recovery_first_, recovery_end_) this cycle, none when they are equal.
  AlignedVector<float> recovery_accel_, recovery_steering_rate_;
  int recovery_first_ = 0, recovery_end_ = 0;
  // Scene time (s) since which the ego has been stopped off its path's
  // heading without a break, or kNotStuck.
  static constexpr double kNotStuck = -1e300;
  double stuck_since_ = kNotStuck;
  float prev_accel_ = 0.0f, prev_steering_rate_ = 0.0f;
  std::uint64_t cycle_ = 0;
  double temperature_ = 1.0;  // beta used by the last update

  // Per-cycle inputs in the ego-centred frame.
  EgoState ego_;
  float init_[5] = {};
  float target_speed_ = 0.0f;
  RoutePath path_;

  // Sample buffers, rows layout [k * stride + i].
  AlignedVector<float> accel_, steering_rate_;               // T rows: perturbed, then effective
  AlignedVector<float> x_, y_, heading_, speed_, steering_;  // T + 1 rows
  AlignedVector<float> tracking_, speed_cost_, effort_, terminal_, total_, weights_, scratch_;

  // One-sample buffers to evaluate the chosen sequence with the same kernels.
  AlignedVector<float> best_accel_, best_steering_rate_;
  AlignedVector<float> bx_, by_, bh_, bv_, bd_;
};

}  // namespace aimppi::detail
