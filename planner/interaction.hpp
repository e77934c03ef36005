// The interaction-aware stages of a planning cycle (paper, Algorithm 1):
//
//   prepare(scene)   serial: choose the agents, tokenise their histories and
//                    the ego's, segment the map (ego-centred frame), check
//                    the agents against the training ranges (planner/ood.hpp)
//   encode()         serial, may overlap the MPPI rollouts (reads only what
//                    prepare() set): the predictor's map keys/values and
//                    shared history pass
//   cluster(samples) serial, after encode(): k-means over the sampled
//                    controls, one ego plan per cluster (its medoid's
//                    trajectory), the ego's forced tokens
//   predict(g)       per cluster: B autoregressive rollouts of every agent,
//                    the ego teacher-forced to the cluster's plan
//   risk(u)          per unit of samples: per-step mixture weights from the
//                    accumulated log-likelihoods, joint collision
//                    probability of each sample (an agent outside the
//                    training ranges with sigma * risk.ood_sigma_scale), risk cost
//   diagnose(...)    serial: intents, range flags and collision profile of
//                    the plan (each agent with the geometry risk() used)
//
// The method (ours or a baseline) only changes how groups, ego plans and
// weights are formed; docs/planner.md lists the differences. Everything is
// sized in setup(); the stages allocate nothing. predict() and risk() may run
// concurrently for distinct groups / units; results do not depend on the
// order they run in.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "aimppi/options.hpp"
#include "aimppi/plan.hpp"
#include "aimppi/types.hpp"
#include "engine/map_tokens.hpp"
#include "engine/model_weights.hpp"
#include "engine/sampler.hpp"
#include "engine/tokens.hpp"
#include "kernels/aligned.hpp"
#include "kernels/kernels.hpp"
#include "planner/clustering.hpp"
#include "planner/sample_view.hpp"

namespace aimppi::detail {

// Per-step mixture weights of one agent (paper eqs. 7-9): log_lik holds the
// per-step log-likelihoods [tokens][rollouts] of its rollouts; weights[t][b]
// = pi_t(b) / sum_b' pi_t(b') with log pi_t(b) = sum_{s <= t} log_lik[s][b],
// by log-sum-exp. `frozen` (baseline 4) repeats step 0's weights over the
// horizon. Rollouts with -inf likelihood get weight 0; if every rollout
// has, the weights are uniform. running: scratch of `rollouts` floats.
void mixture_weights(const float* log_lik, int tokens, int rollouts, bool frozen, float* running,
                     float* weights);

class InteractionStage {
 public:
  InteractionStage();
  ~InteractionStage();

  // `model` must outlive the stage. threads: concurrent predict() calls.
  Status setup(const PlannerOptions& options, const engine::Model& model,
               const kernels::KernelTable& kernels, int stride, int threads);

  Status prepare(const Scene& scene, const Point2& origin);
  Status encode();
  // active_clusters <= the configured clusters (the time budget may lower it).
  Status cluster(const SampleView& samples, int active_clusters);

  int groups() const;          // sampler groups (configured)
  int units() const;           // risk units (configured clusters)
  int active_groups() const;   // groups predicted this cycle
  int flagged_agents() const;  // predicted agents outside the training ranges (after prepare)
  // The predictor group whose rollouts risk unit u reads (-1: none).
  int unit_group(int unit) const;
  void predict(int group);
  // Adds each of the unit's samples' risk cost to risk_cost[i].
  void risk(int unit, const SampleView& samples, float* risk_cost);

  // Intents, collision profile and the risk cost of the plan's trajectory
  // (T + 1 states, ego-centred float frame; d.chosen.risk) given the
  // importance weights of the samples.
  void diagnose(const ChosenPath& plan, const float* weights, int samples, Diagnostics& d);
  double counted_flops() const;
  const Status& sampler_status() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aimppi::detail
