// Batched autoregressive rollouts of the predictor (docs/model_spec.md §8).
//
// One call samples R = groups x rollouts rollouts of A agents (ego first)
// over K future token steps (0.5 s each) from a shared history of h token
// steps and a shared map. The ego is teacher-forced per group (each group
// follows its own prescribed ego trajectory: the planner's clusters) or
// sampled like the others (EgoMode::kFree).
//
// Sampling, per agent and step, from the logits l scoring the next token:
//  - candidates: the top_k largest logits (ties: lower index), or the whole
//    vocabulary when top_k == 0, top_k >= vocab or greedy;
//  - weights p_i ∝ exp((l_i - l_max) / temperature) over the candidates;
//  - greedy: the largest logit (lowest index among ties); otherwise an
//    inverse-CDF draw with a uniform u in [0, 1): candidates in decreasing
//    logit order (top-K) or increasing token index (whole vocabulary), the
//    first whose cumulative weight exceeds u * sum;
//  - u = (r0 >> 8) * 2^-24 with r0 the first output of Philox4x32-10, key
//    {seed low ^ 0x656e6731, seed high}, counter {rollout, agent, step,
//    cycle}; rollout = group * rollouts + index in the group, step = future
//    step; so results do not depend on threads or on the order groups run in;
//  - log_lik = log p of the chosen token (renormalised over the candidates);
//    a teacher-forced ego token outside the top-K set gets -infinity.
//
// Call sequence per planning cycle: prepare() (map keys/values, the shared
// history pass, the ego's forced tokens; or in two parts, prepare_shared()
// for the first two, which need no ego plan, then prepare_plan() with the
// ego plans), then run_group(g) for every group
// (from any threads, each g once), or run_serial()/run_parallel(); then read
// output(). Everything is sized in the constructor: no allocation afterwards
// (run_parallel relies on oneTBB's task pools, which are reused).
//
// Thread-safety: prepare() must not overlap any other call; run_group() is
// safe concurrently for distinct groups; up to `workers` groups compute at
// once (more concurrent callers wait for a free workspace). Results are
// bit-identical whatever the number of threads and the order of groups.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "aimppi/status.hpp"
#include "engine/map_tokens.hpp"
#include "engine/model_weights.hpp"
#include "engine/tokens.hpp"

namespace aimppi::engine {

enum class EgoMode : std::uint8_t { kForced = 0, kFree = 1 };

// The planner fills these from PredictionOptions (planner/interaction.cpp);
// the initialisers are the smallest valid call, not the planner's defaults.
struct SamplerOptions {
  int groups = 1;            // rollout groups (the planner's clusters), >= 1
  int rollouts = 1;          // rollouts per group, >= 1
  int max_agents = 1;        // agents per call including the ego, >= 1
  int max_map_segments = 0;  // >= 0
  int history_steps = 1;     // h, token steps of history, >= 1
  int future_steps = 1;      // K, token steps sampled, >= 1
  int top_k = 0;             // candidates per draw; 0 = whole vocabulary
  float temperature = 1.0f;  // > 0
  bool greedy = false;       // take the most likely token instead of sampling
  EgoMode ego = EgoMode::kForced;
  int workers = 1;    // workspaces = groups computed at once, in [1, 64]
  std::string isa;    // dense kernels: "" best, else a cpu::name() ("sse2", "avx2", "avx512")
  bool bf16 = false;  // bf16 products with the avx512 kernels on AVX512_BF16 CPUs
  bool record_logits = false;  // keep every step's logits in the output (tests)

  Status validate() const;
};

struct SamplerInput {
  int agents = 0;  // A <= max_agents, the ego first
  // History, time-major [history_steps, agents]: token of step t, the
  // reconstructed pose at its end, validity. Agents valid at the last
  // history step are simulated; the others are not.
  std::span<const std::int32_t> history_tokens;
  std::span<const Pose> history_poses;
  std::span<const std::uint8_t> history_valid;
  std::span<const MapSegment> map;  // <= max_map_segments
  // Forced mode: per group, the prescribed ego poses at the next K token
  // boundaries (0.5 s, 1.0 s, ...), [groups, future_steps].
  std::span<const Pose> ego_plan;
  std::uint64_t seed = 0;
  std::uint32_t cycle = 0;  // planning cycle: fresh draws each cycle with one seed
  // Optional uniforms replacing Philox, [groups * rollouts, agents,
  // future_steps] (tests and parity checks).
  std::span<const float> uniforms;
};

struct SamplerOutput {
  int groups = 0, rollouts = 0, agents = 0, steps = 0, vocab = 0;
  // [groups, agents, steps, rollouts]: token k_{h+s} and its log-likelihood;
  // token -1 and log_lik 0 for agents not simulated.
  const std::int32_t* tokens = nullptr;
  const float* log_lik = nullptr;
  // [groups, agents, 5 * steps, rollouts]: poses every 0.1 s after the last
  // history boundary (m, rad); agents not simulated hold their last pose.
  const float* x = nullptr;
  const float* y = nullptr;
  const float* heading = nullptr;
  const std::uint8_t* simulated = nullptr;  // [agents]
  // record_logits: [groups, steps, rollouts * agents, vocab], row = rollout * agents + agent.
  const float* logits = nullptr;

  std::size_t token_index(int g, int a, int s, int b) const {
    return ((static_cast<std::size_t>(g) * agents + a) * steps + s) * rollouts + b;
  }
  std::size_t pose_index(int g, int a, int j, int b) const {
    return ((static_cast<std::size_t>(g) * agents + a) * kStepsPerToken * steps + j) * rollouts + b;
  }
};

class Sampler {
 public:
  // `model` must outlive the sampler.
  Sampler(const Model& model, const SamplerOptions& options);
  ~Sampler();
  Sampler(const Sampler&) = delete;
  Sampler& operator=(const Sampler&) = delete;

  const Status& setup_status() const;
  const SamplerOptions& options() const;
  const char* isa() const;  // the dense kernels in use
  bool bf16() const;        // whether the bf16 products are in use

  Status prepare(const SamplerInput& input);
  // prepare() in two parts: everything but input.ego_plan (validation, map
  // keys/values, history pass), then the plans' forced tokens. The planner
  // runs the first while the MPPI samples roll out and are clustered.
  // prepare_plan() fails unless the last prepare_shared() succeeded.
  Status prepare_shared(const SamplerInput& input);
  Status prepare_plan(std::span<const Pose> ego_plan);
  Status run_group(int group);
  Status run_serial();
  // Groups in parallel with tbb::parallel_for in the calling thread's arena.
  Status run_parallel();

  const SamplerOutput& output() const;
  // FLOPs counted since prepare() / prepare_shared(): map encoding, history
  // pass, finished groups.
  double counted_flops() const;
  // agents x rollouts x steps of the prepared call (ego included).
  long agent_tokens() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aimppi::engine
