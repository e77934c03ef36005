// The interaction stage's setup, its clustering of the samples and the
// predictor's rollouts per cluster; the scene's encoding is in
// planner/interaction_scene.cpp, the risk stage in interaction_risk.cpp, the
// plan's diagnostics in interaction_diagnose.cpp.
#include "planner/interaction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "planner/interaction_impl.hpp"

namespace aimppi::detail {

InteractionStage::InteractionStage() : impl_(std::make_unique<Impl>()) {}
InteractionStage::~InteractionStage() = default;

int InteractionStage::groups() const {
  return impl_->groups;
}
int InteractionStage::units() const {
  return impl_->units;
}
int InteractionStage::active_groups() const {
  return impl_->active;
}
int InteractionStage::flagged_agents() const {
  return impl_->ood.agents;
}
int InteractionStage::unit_group(int u) const {
  return impl_->unit_grp[u];
}
const Status& InteractionStage::sampler_status() const {
  return impl_->sampler_status;
}
double InteractionStage::counted_flops() const {
  return impl_->sampler->counted_flops();
}

Status InteractionStage::setup(const PlannerOptions& o, const engine::Model& model,
                               const kernels::KernelTable& kernels, int stride, int threads) {
  Impl& m = *impl_;
  m.opt = o;
  m.method = o.method;
  m.model = &model;
  m.kernels = &kernels;
  m.samples = o.mppi.samples;
  m.steps = o.mppi.steps;
  m.stride = stride;
  m.tokens = m.steps / kStepsPerToken;
  const auto& p = o.prediction;
  const bool clustered = uses_clusters(o.method);
  m.groups = clustered ? std::min(p.clusters, m.samples) : 1;
  m.units = std::min(p.clusters, m.samples);
  m.rollouts = o.method == Method::kUnimodal ? 1 : p.rollouts;
  m.max_agents = p.max_agents;
  m.center_offset = o.vehicle.center_offset();

  const auto& arch = model.arch();
  m.vocab = std::make_unique<engine::Vocabulary>();
  if (Status s =
          engine::Vocabulary::create(model.weights().vocab_poses, arch.vocab, arch.token_box_length,
                                     arch.token_box_width, m.vocab.get());
      !s) {
    return s;
  }
  engine::SamplerOptions so;
  so.groups = m.groups;
  so.rollouts = m.rollouts;
  so.max_agents = m.max_agents + 1;
  so.max_map_segments = p.max_map_segments;
  so.history_steps = kHistoryTokens;
  so.future_steps = m.tokens;
  so.top_k = p.top_k;
  so.temperature = static_cast<float>(p.temperature);
  so.greedy = o.method == Method::kUnimodal;
  so.ego = o.method == Method::kPredictThenPlan ? engine::EgoMode::kFree : engine::EgoMode::kForced;
  so.workers = std::max(1, threads);
  so.bf16 = p.precision == Precision::kBf16;
  m.sampler = std::make_unique<engine::Sampler>(model, so);
  if (!m.sampler->setup_status()) return m.sampler->setup_status();

  m.kmeans.setup(m.samples, 2 * m.tokens, m.groups);
  const int a_cap = m.max_agents + 1;
  m.agent_index.assign(a_cap, -1);
  m.agent_id.assign(a_cap, 0);
  m.agent_ood.assign(a_cap, 0);
  m.worst_case.setup(a_cap);
  m.range_check.setup(model.training_ranges(), p.check_ranges);
  m.candidates.reserve(kMaxSceneAgents);
  m.ids.reserve(kMaxSceneAgents);
  m.trajectory.assign(kHistorySamples, {});
  m.trajectory_valid.assign(kHistorySamples, 1);
  m.token_scratch.assign(kHistoryTokens, 0);
  m.recon_scratch.assign(kHistoryTokens, {});
  m.valid_scratch.assign(kHistoryTokens, 0);
  m.history_tokens.assign(kHistoryTokens * a_cap, 0);
  m.history_poses.assign(kHistoryTokens * a_cap, {});
  m.history_valid.assign(kHistoryTokens * a_cap, 0);
  m.all_segments.assign(std::max(4 * p.max_map_segments, 4096), {});
  m.segments.assign(p.max_map_segments, {});
  m.segment_order.assign(m.all_segments.size(), {});
  m.ego_plan.assign(static_cast<std::size_t>(m.groups) * m.tokens, {});
  m.identity.resize(m.samples);
  for (int i = 0; i < m.samples; ++i) m.identity[i] = i;
  m.unit_begin.assign(m.units, 0);
  m.unit_end.assign(m.units, 0);
  m.unit_grp.assign(m.units, -1);

  auto size_scratch = [&](Impl::Scratch& s, int n) {
    for (auto* v : {&s.ex, &s.ey, &s.ec, &s.es, &s.p, &s.survival, &s.cost}) v->assign(n, 0.0f);
    for (auto* v : {&s.mx, &s.my, &s.mc, &s.ms, &s.mw, &s.running}) v->assign(m.rollouts, 0.0f);
    s.weights.assign(static_cast<std::size_t>(a_cap) * m.tokens * m.rollouts, 0.0f);
  };
  m.scratch.resize(m.units);
  for (auto& s : m.scratch) size_scratch(s, m.samples);
  size_scratch(m.diag, 1);
  m.plan_cx.assign(static_cast<std::size_t>(m.steps) + 1, 0.0f);
  m.plan_cy.assign(static_cast<std::size_t>(m.steps) + 1, 0.0f);
  m.near_d2.assign(m.rollouts, 0.0f);
  m.near_plan.assign(m.rollouts, 0);
  m.near_agent.assign(m.rollouts, 0);

  // Circle footprints: `circles` equal circles covering each box along its
  // length (radius = half the diagonal of one slice).
  auto cover = [](int n, double length, double width, double rear, float* offsets) {
    const double slice = length / n;
    for (int c = 0; c < n; ++c) offsets[c] = static_cast<float>(-rear + slice * (c + 0.5));
    return static_cast<float>(0.5 * std::hypot(slice, width));
  };
  const int n = o.risk.circles;
  m.geometry.ego_circles = n;
  m.geometry.ego_radius =
      cover(n, o.vehicle.length, o.vehicle.width, o.vehicle.rear_overhang, m.geometry.ego_offsets);
  m.geometry.agent_circles = n;
  // Agents: the nominal 4.8 m x 2.0 m box of the tokens, centred.
  m.geometry.agent_radius = cover(n, arch.token_box_length, arch.token_box_width,
                                  0.5 * arch.token_box_length, m.geometry.agent_offsets);
  m.geometry.sigma = o.risk.sigma;
  // b = R / sigma in double: the disk kernel's documented domain bounds it.
  const double r_pair = static_cast<double>(m.geometry.ego_radius + m.geometry.agent_radius);
  const double b = r_pair / o.risk.sigma;
  if (b > kernels::kDiskMaxB) {
    return Status::format(StatusCode::kInvalidOption,
                          "risk.sigma = %g: (ego + agent circle radii) / sigma = %.4g / %g = %.4g "
                          "exceeds the risk kernel's domain of %g; sigma must be >= %.4g m",
                          o.risk.sigma, r_pair, o.risk.sigma, b, kernels::kDiskMaxB,
                          r_pair / kernels::kDiskMaxB);
  }
  if (o.risk.tabulated) kernels::tabulate_disk(m.geometry, kDiskTablePerSigma, m.disk_table);
  m.ood_geometry =
      widened_geometry(m.geometry, o.risk.ood_sigma_scale, kDiskTablePerSigma, m.ood_disk_table);
  float far_agent = 0.0f, far_ego = 0.0f;
  for (int c = 0; c < m.geometry.agent_circles; ++c)
    far_agent = std::max(far_agent, std::abs(m.geometry.agent_offsets[c]));
  for (int e = 0; e < m.geometry.ego_circles; ++e)
    far_ego = std::max(far_ego, std::abs(m.geometry.ego_offsets[e]));
  const float reach = m.geometry.ego_radius + m.geometry.agent_radius + far_agent + far_ego + 0.01f;
  m.mc_reach2 = reach * reach;
  return Status::ok();
}

Status InteractionStage::cluster(const SampleView& v, int active_clusters) {
  Impl& m = *impl_;
  for (auto& sc : m.scratch) sc.evaluations = 0.0;  // risk terms are counted per cycle
  const bool clustered = uses_clusters(m.method);
  auto plan_of = [&](int g, int sample) {
    for (int t = 0; t < m.tokens; ++t) {
      const std::size_t k = static_cast<std::size_t>((t + 1) * kStepsPerToken) * v.stride + sample;
      const float h = v.heading[k];
      m.ego_plan[static_cast<std::size_t>(g) * m.tokens + t] = {
          v.x[k] + static_cast<float>(m.center_offset) * std::cos(h),
          v.y[k] + static_cast<float>(m.center_offset) * std::sin(h), h};
    }
  };
  if (clustered) {
    // Features: box-centre positions at the token boundaries, in metres,
    // one row per dimension.
    float* f = m.kmeans.features();
    const std::size_t n = static_cast<std::size_t>(v.samples);
    for (int t = 0; t < m.tokens; ++t) {
      const std::size_t row = static_cast<std::size_t>((t + 1) * kStepsPerToken) * v.stride;
      const float off = static_cast<float>(m.center_offset);
      for (int i = 0; i < v.samples; ++i) {
        const float h = v.heading[row + i];
        f[2 * t * n + i] = v.x[row + i] + off * std::cos(h);
        f[(2 * t + 1) * n + i] = v.y[row + i] + off * std::sin(h);
      }
    }
    m.kmeans.cluster(std::clamp(active_clusters, 1, m.groups), m.opt.prediction.kmeans_iterations,
                     m.opt.mppi.seed ^ (0x6b6d65616e73ull + m.cycle));
    m.active = m.kmeans.clusters();
    for (int g = 0; g < m.groups; ++g) {
      const int med = g < m.active ? m.kmeans.medoid(g) : -1;
      plan_of(g, med >= 0 ? med : 0);
    }
    m.order = m.kmeans.order();
    for (int u = 0; u < m.units; ++u) {
      const bool live = u < m.active && m.kmeans.size(u) > 0;
      m.unit_begin[u] = live ? m.kmeans.begin(u) : 0;
      m.unit_end[u] = live ? m.kmeans.end(u) : 0;
      m.unit_grp[u] = live ? u : -1;
    }
  } else {
    // One group shared by every sample: baseline 2 conditions on the warm
    // start (sample 0 is the unperturbed shifted previous optimum),
    // baseline 1 lets the model roll the ego out itself.
    m.active = 1;
    plan_of(0, 0);
    m.order = m.identity.data();
    for (int u = 0; u < m.units; ++u) {
      m.unit_begin[u] = static_cast<int>(static_cast<long>(m.samples) * u / m.units);
      m.unit_end[u] = static_cast<int>(static_cast<long>(m.samples) * (u + 1) / m.units);
      m.unit_grp[u] = 0;
    }
  }
  m.sampler_status = m.shared_status
                         ? m.sampler->prepare_plan({m.ego_plan.data(), m.ego_plan.size()})
                         : m.shared_status;
  return m.sampler_status;
}

void InteractionStage::predict(int group) {
  Impl& m = *impl_;
  if (group >= m.active || !m.sampler_status) return;
  const Status s = m.sampler->run_group(group);
  (void)s;  // errors are reported by prepare(); run_group only repeats them
}

}  // namespace aimppi::detail
