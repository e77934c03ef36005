// The sampling core of one MPPI planning cycle, split into stages that the
// flow graph (graph/) schedules:
//
//   prepare(scene)   serial: validate the scene, build the reference path,
//                    fix the ego-centred frame.
//   run_chunk(c)     parallel over chunks of samples: Philox noise, perturb
//                    the warm start, clamp, roll out, path-tracking cost.
//   encode()         interaction-aware methods, may run beside the chunks:
//                    the predictor's shared pass (InteractionStage)
//   cluster()        serial, after the chunks and encode(): k-means, the ego
//                    plans and their forced tokens
//   predict(g)/risk(u) per cluster: rollouts of the predictor, risk costs
//   finalize(plan)   serial: importance weights, weighted update, the plan's
//                    trajectory and cost breakdown, shifted warm start.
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
#include "planner/interaction.hpp"
#include "planner/route.hpp"

namespace aimppi::detail {

class MppiCore {
 public:
  // options must be valid (checked by the caller). interaction: the
  // interaction-aware stages (set up by the caller), or null for tracking.
  void setup(const PlannerOptions& options, const kernels::KernelTable& kernels,
             InteractionStage* interaction = nullptr);
  int stride() const { return stride_; }

  int chunk_count() const { return chunks_; }
  const kernels::KernelTable& kernels() const { return *kernels_; }

  Status prepare(const Scene& scene);
  void run_chunk(int chunk);
  // The predictor's shared pass (may run while the chunks roll out), then
  // the clustering (after both).
  Status encode();
  Status cluster(int active_clusters);
  void predict(int group) { interaction_->predict(group); }
  void risk(int unit) { interaction_->risk(unit, view(), risk_.data()); }
  InteractionStage* interaction() const { return interaction_; }
  void finalize(Plan& plan);

  // Forgets the warm start and the last applied control.
  void reset();
  std::uint64_t cycle() const { return cycle_; }

  // Replaces the warm start (steps values each).
  void set_warm_start(const float* accel, const float* steering_rate);

  // Read access to the last cycle, for tests and diagnostics.
  float warm_start_accel(int k) const { return nominal_accel_[k]; }
  float warm_start_steering_rate(int k) const { return nominal_steer_[k]; }
  float sample_accel(int k, int i) const {
    return accel_[static_cast<std::size_t>(k) * stride_ + i];
  }
  float sample_steering_rate(int k, int i) const {
    return steer_[static_cast<std::size_t>(k) * stride_ + i];
  }
  float sample_cost(int i) const { return total_[i]; }
  float sample_risk(int i) const { return risk_[i]; }
  float sample_weight(int i) const { return weights_[i]; }
  int samples() const { return samples_; }
  int steps() const { return steps_; }

 private:
  float* row(AlignedVector<float>& v, int k) {
    return v.data() + static_cast<std::size_t>(k) * stride_;
  }
  kernels::TrackingParams tracking_params() const;
  kernels::WeightsSummary compute_weights();
  void prepare_stop();  // the stop samples of a cycle with flagged agents
  SampleView view() const;

  PlannerOptions opt_;
  const kernels::KernelTable* kernels_ = nullptr;
  kernels::BicycleParams bike_;
  int samples_ = 0, steps_ = 0, stride_ = 0, chunk_ = 0, chunks_ = 0;

  // Warm start (nominal control sequence) and last applied control.
  AlignedVector<float> nominal_accel_, nominal_steer_;
  // The stop some samples are drawn around (MppiOptions::ood_stop_fraction):
  // samples [stop_first_, samples_) this cycle, none when stop_first_ = samples_.
  AlignedVector<float> stop_accel_;
  int stop_first_ = 0;
  float prev_accel_ = 0.0f, prev_steer_ = 0.0f;
  std::uint64_t cycle_ = 0;
  double temperature_ = 1.0;  // beta used by the last update

  // Per-cycle inputs in the ego-centred frame.
  EgoState ego_;
  float init_[5] = {};
  float target_speed_ = 0.0f;
  RoutePath path_;

  // Sample buffers, rows layout [k * stride + i].
  AlignedVector<float> accel_, steer_;                       // T rows: perturbed, then effective
  AlignedVector<float> x_, y_, heading_, speed_, steering_;  // T + 1 rows
  AlignedVector<float> tracking_, speed_cost_, effort_, terminal_, total_, weights_, scratch_;
  AlignedVector<float> risk_;  // risk cost per sample (interaction-aware methods)
  InteractionStage* interaction_ = nullptr;

  // One-sample buffers to evaluate the chosen sequence with the same kernels.
  AlignedVector<float> best_accel_, best_steer_;
  AlignedVector<float> bx_, by_, bh_, bv_, bd_;
};

}  // namespace aimppi::detail
