// Private to the interaction stage (planner/interaction.cpp: setup,
// clustering, prediction; interaction_scene.cpp: the scene's selection and
// encoding; interaction_risk.cpp: the mixtures and the risk cost;
// interaction_diagnose.cpp: the plan's diagnostics): the state behind
// InteractionStage. Not for other users.
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "engine/model_weights.hpp"
#include "planner/clustering.hpp"
#include "planner/interaction.hpp"
#include "planner/ood.hpp"

namespace aimppi::detail {

inline constexpr int kHistoryTokens = 2;    // 1 s of history at the token level
inline constexpr int kHistorySamples = 11;  // poses at -1.0, -0.9, ..., 0 s
// Disk-probability table resolution (entries per sigma): linear
// interpolation errs by < 3e-7 (kernels.hpp, build_disk_table).
inline constexpr int kDiskTablePerSigma = 512;
// Agents a scene may hold (buffers of the selection are sized for it).
inline constexpr int kMaxSceneAgents = 4096;

inline bool uses_clusters(Method m) {
  return m == Method::kOurs || m == Method::kUnimodal || m == Method::kPassive;
}

struct InteractionStage::Impl {
  PlannerOptions opt;
  Method method = Method::kOurs;
  const engine::Model* model = nullptr;
  const kernels::KernelTable* kernels = nullptr;
  std::unique_ptr<engine::Vocabulary> vocab;
  std::unique_ptr<engine::Sampler> sampler;
  Status sampler_status;
  Status shared_status;  // of encode()
  KMeans kmeans;
  kernels::RiskGeometry geometry;
  std::vector<float> disk_table;  // see RiskOptions::tabulated
  // Outside the training ranges (planner/ood.hpp): reasons per agent
  // [max_agents + 1] (0 = ego), the cycle's summary, the widened geometry.
  RangeCheck range_check;
  std::vector<std::uint32_t> agent_ood;
  RangeFlags ood;
  kernels::RiskGeometry ood_geometry;
  std::vector<float> ood_disk_table;
  ConstantVelocity worst_case;  // of the flagged agents (risk.ood_worst_case)
  // Monte Carlo prefilter: a draw can touch a sample only if their reference
  // points lie within this distance (squared; m^2), the pair radius plus both
  // farthest circle offsets plus 1 cm for the float rounding of the exact
  // test (triangle inequality). The offsets are sigma's alone, so one value
  // serves both geometries; set at setup.
  float mc_reach2 = 0.0f;

  int samples = 0, steps = 0, stride = 0, tokens = 0;
  int groups = 0, units = 0, rollouts = 0, max_agents = 0;
  int active = 0;  // groups predicted this cycle
  int agents = 0;  // agents of the cycle, ego included
  double center_offset = 0.0;

  // Scene encoding.
  std::vector<int> agent_index;                    // scene agent of predictor agent a >= 1
  std::vector<std::int32_t> agent_id;              // [max_agents + 1]
  std::vector<std::pair<double, int>> candidates;  // (distance, scene index)
  std::vector<std::int32_t> ids;                   // scratch of the unique-id check
  int overlapping = 0;                             // agents whose box overlaps the ego's now
  std::vector<engine::Pose> trajectory;            // [11] scratch
  std::vector<std::uint8_t> trajectory_valid;      // [11]
  std::vector<int> token_scratch;
  std::vector<engine::Pose> recon_scratch;
  std::vector<std::uint8_t> valid_scratch;
  std::vector<std::int32_t> history_tokens;  // [2, A]
  std::vector<engine::Pose> history_poses;   // [2, A]
  std::vector<std::uint8_t> history_valid;   // [2, A]
  std::vector<engine::MapSegment> all_segments, segments;
  std::vector<std::pair<float, int>> segment_order;
  int segment_count = 0;
  std::vector<engine::Pose> ego_plan;  // [groups, tokens]
  std::uint64_t cycle = 0;

  // Risk units: samples order[unit_begin[u] .. unit_end[u]) read group unit_grp[u].
  std::vector<int> identity, unit_begin, unit_end, unit_grp;
  const int* order = nullptr;

  // Per-unit scratch (units run concurrently).
  struct Scratch {
    AlignedVector<float> ex, ey, ec, es, p, survival, cost;  // [samples]
    AlignedVector<float> mx, my, mc, ms, mw, running;        // [rollouts]
    AlignedVector<float> weights;                            // [agents, tokens, rollouts]
    double evaluations = 0.0;  // (sample, step, agent, component) risk terms of the last cycle
  };
  std::vector<Scratch> scratch;
  Scratch diag;  // for diagnose()
  // diagnose()'s intents: the plan's box centres [steps + 1], and per
  // rollout the nearest approach so far (squared distance, plan step,
  // agent step) [rollouts].
  AlignedVector<float> plan_cx, plan_cy, near_d2;
  std::vector<int> near_plan, near_agent;

  const kernels::RiskGeometry& geometry_of(int a) const {
    return agent_ood[a] != 0 ? ood_geometry : geometry;
  }
  void weights_for_group(int g, Scratch& s) const;
  void gather_ego(const SampleView& v, int unit, int k, Scratch& s) const;
  void mixture_at(int g, int a, int k, const Scratch& s, Scratch& m) const;
  void monte_carlo(int g, int a, int k, int n, Scratch& s, std::uint32_t unit) const;
  bool scores_worst_case(int a) const { return opt.risk.ood_worst_case && agent_ood[a] != 0; }
  void worst_case_term(int a, int k, int n, Scratch& s) const;
  Status select_agents(const Scene& scene, const Point2& origin);
  Status encode_map(const Scene& scene, const Point2& origin);
};

}  // namespace aimppi::detail
