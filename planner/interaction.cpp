#include "planner/interaction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "planner/interaction_impl.hpp"
#include "planner/scene_checks.hpp"

namespace aimppi::detail {

namespace {

// Box centre of the ego from its rear-axle state.
engine::Pose ego_box(const EgoState& s, double offset, const Point2& origin) {
  return {static_cast<float>(s.x + offset * std::cos(s.heading) - origin.x),
          static_cast<float>(s.y + offset * std::sin(s.heading) - origin.y),
          static_cast<float>(wrap_angle(s.heading))};
}

}  // namespace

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
  if (o.risk.tabulated) tabulate_disk(m.geometry, kDiskTablePerSigma, m.disk_table);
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

Status InteractionStage::Impl::select_agents(const Scene& scene, const Point2& origin) {
  candidates.clear();
  if (scene.agents.size() > candidates.capacity()) {
    return Status::format(StatusCode::kOversizedInput, "scene.agents has %d agents: at most %d",
                          static_cast<int>(scene.agents.size()),
                          static_cast<int>(candidates.capacity()));
  }
  if (Status s = check_unique_ids(scene.agents, ids); !s) return s;
  for (std::size_t h = 0; h < scene.ego_history.size(); ++h) {
    if (!is_finite(scene.ego_history[h])) {
      return Status::format(StatusCode::kInvalidInput,
                            "scene.ego_history[%d] is not finite or has negative speed",
                            static_cast<int>(h));
    }
  }
  overlapping = 0;
  for (std::size_t i = 0; i < scene.agents.size(); ++i) {
    const auto& a = scene.agents[i];
    if (!std::isfinite(a.length) || !std::isfinite(a.width) || a.length <= 0.0 || a.width <= 0.0) {
      return Status::format(StatusCode::kInvalidInput,
                            "scene.agents[%d] (id %d) size %g x %g m: must be finite and > 0",
                            static_cast<int>(i), a.id, a.length, a.width);
    }
    if (a.history.empty()) {
      return Status::format(StatusCode::kInvalidInput,
                            "scene.agents[%d] (id %d) has no history: at least the current pose "
                            "is needed",
                            static_cast<int>(i), a.id);
    }
    for (std::size_t h = 0; h < a.history.size(); ++h) {
      const auto& q = a.history[h];
      if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.heading) ||
          !std::isfinite(q.speed)) {
        return Status::format(StatusCode::kInvalidInput,
                              "scene.agents[%d] (id %d).history[%d] is not finite",
                              static_cast<int>(i), a.id, static_cast<int>(h));
      }
    }
    overlapping += boxes_overlap(opt.vehicle, scene.ego, a) ? 1 : 0;
    const auto& now = a.history.back();
    const double d = std::hypot(now.x - scene.ego.x, now.y - scene.ego.y);
    if (d <= opt.prediction.agent_radius) {
      candidates.emplace_back(d, static_cast<int>(i));
    }
  }
  const int keep = std::min<int>(max_agents, static_cast<int>(candidates.size()));
  std::partial_sort(candidates.begin(), candidates.begin() + keep, candidates.end());
  agents = keep + 1;

  // History of predictor agent a (0 = ego) as 11 poses at 0.1 s, extended
  // backwards at constant speed and heading where the observation is shorter.
  auto tokenize_agent = [&](int a) -> Status {
    int count = 0;
    if (Status s = engine::tokenize(*vocab, trajectory, trajectory_valid, 0, token_scratch,
                                    recon_scratch, valid_scratch, &count);
        !s) {
      return s;
    }
    for (int t = 0; t < kHistoryTokens; ++t) {
      const std::size_t at = static_cast<std::size_t>(t) * agents + a;
      history_tokens[at] = t < count ? token_scratch[t] : 0;
      history_poses[at] = t < count ? recon_scratch[t] : trajectory.back();
      history_valid[at] = t < count ? valid_scratch[t] : 0;
    }
    return Status::ok();
  };
  auto fill = [&](auto pose_at, int available, double speed) {
    // pose_at(j): j-th available pose from the newest (j = 0 current).
    for (int j = 0; j < kHistorySamples; ++j) {
      const int back = kHistorySamples - 1 - j;  // steps before now
      if (back < available) {
        trajectory[j] = pose_at(back);
      } else {
        const engine::Pose first = pose_at(available - 1);
        const float dt = 0.1f * static_cast<float>(back - (available - 1));
        trajectory[j] = {first.x - static_cast<float>(speed) * dt * std::cos(first.heading),
                         first.y - static_cast<float>(speed) * dt * std::sin(first.heading),
                         first.heading};
      }
    }
  };
  // The ego.
  const auto& eh = scene.ego_history;
  const int ego_avail = 1 + static_cast<int>(std::min<std::size_t>(eh.size(), kHistorySamples));
  fill(
      [&](int back) {
        const EgoState& s = back == 0 ? scene.ego : eh[eh.size() - back];
        return ego_box(s, center_offset, origin);
      },
      ego_avail, ego_avail > 1 ? eh[eh.size() - (ego_avail - 1)].speed : scene.ego.speed);
  agent_id[0] = -1;
  if (Status s = tokenize_agent(0); !s) return s;
  for (int k = 0; k < keep; ++k) {
    const auto& a = scene.agents[candidates[k].second];
    const int avail = static_cast<int>(std::min<std::size_t>(a.history.size(), kHistorySamples));
    const auto& h = a.history;
    fill(
        [&](int back) {
          const AgentPose& q = h[h.size() - 1 - back];
          return engine::Pose{static_cast<float>(q.x - origin.x),
                              static_cast<float>(q.y - origin.y),
                              static_cast<float>(wrap_angle(q.heading))};
        },
        avail, h[h.size() - avail].speed);
    agent_index[k + 1] = candidates[k].second;
    agent_id[k + 1] = a.id;
    if (Status s = tokenize_agent(k + 1); !s) return s;
  }
  return Status::ok();
}

Status InteractionStage::Impl::encode_map(const Scene& scene, const Point2& origin) {
  if (scene.map == nullptr || scene.map->lanes.empty()) {
    return Status(StatusCode::kEmptyInput,
                  "scene.map is empty: the interaction-aware methods need the lanes");
  }
  int count = 0;
  if (Status s = engine::segment_map(*scene.map, origin.x, origin.y, all_segments, &count); !s) {
    return s;
  }
  if (count == 0) {
    return Status::format(StatusCode::kEmptyInput,
                          "scene.map has %d lanes but no segment: every centreline has fewer "
                          "than 2 points or no length",
                          static_cast<int>(scene.map->lanes.size()));
  }
  // The nearest segments to the ego (middle points), within the radius.
  const float r2 = static_cast<float>(opt.prediction.map_radius * opt.prediction.map_radius);
  int n = 0;
  for (int i = 0; i < count; ++i) {
    const auto& sg = all_segments[i];
    const float d2 = sg.mid_x * sg.mid_x + sg.mid_y * sg.mid_y;
    if (d2 <= r2) segment_order[n++] = {d2, i};
  }
  const int keep = std::min<int>(n, static_cast<int>(segments.size()));
  std::partial_sort(segment_order.begin(), segment_order.begin() + keep, segment_order.begin() + n);
  for (int i = 0; i < keep; ++i) segments[i] = all_segments[segment_order[i].second];
  segment_count = keep;
  return Status::ok();
}

Status InteractionStage::prepare(const Scene& scene, const Point2& origin) {
  Impl& m = *impl_;
  if (Status s = m.encode_map(scene, origin); !s) return s;
  if (Status s = m.select_agents(scene, origin); !s) return s;
  // Predictor agent a >= 1 is scene agent agent_index[a].
  m.ood = m.range_check.check(scene, &m.agent_index[1], m.agents - 1, &m.agent_ood[1]);
  if (m.ood.agents > 0) m.worst_case.set(scene, &m.agent_index[1], m.agents - 1, origin);
  ++m.cycle;
  m.shared_status = Status(StatusCode::kInternal, "interaction: encode() did not run this cycle");
  return Status::ok();
}

Status InteractionStage::encode() {
  Impl& m = *impl_;
  engine::SamplerInput in;
  in.agents = m.agents;
  const std::size_t h = static_cast<std::size_t>(kHistoryTokens) * m.agents;
  in.history_tokens = {m.history_tokens.data(), h};
  in.history_poses = {m.history_poses.data(), h};
  in.history_valid = {m.history_valid.data(), h};
  in.map = {m.segments.data(), static_cast<std::size_t>(m.segment_count)};
  in.seed = m.opt.mppi.seed;
  in.cycle = m.cycle;
  m.shared_status = m.sampler->prepare_shared(in);
  return m.shared_status;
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
    // Features: box-centre positions at the token boundaries, in metres.
    float* f = m.kmeans.features();
    const int dims = 2 * m.tokens;
    for (int t = 0; t < m.tokens; ++t) {
      const std::size_t row = static_cast<std::size_t>((t + 1) * kStepsPerToken) * v.stride;
      const float off = static_cast<float>(m.center_offset);
      for (int i = 0; i < v.samples; ++i) {
        const float h = v.heading[row + i];
        f[static_cast<std::size_t>(i) * dims + 2 * t] = v.x[row + i] + off * std::cos(h);
        f[static_cast<std::size_t>(i) * dims + 2 * t + 1] = v.y[row + i] + off * std::sin(h);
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
