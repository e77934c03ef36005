// The interaction stage's risk stage: the per-step mixtures and the risk
// cost of every sample (paper eqs. 9-13). The scene's encoding, clustering
// and prediction are in planner/interaction.cpp, the plan's diagnostics in
// planner/interaction_diagnose.cpp.
#include <Random123/philox.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "planner/interaction.hpp"
#include "planner/interaction_impl.hpp"

namespace aimppi::detail {

void mixture_weights(const float* log_lik, int tokens, int rollouts, bool frozen, float* running,
                     float* weights) {
  std::fill(running, running + rollouts, 0.0f);
  for (int t = 0; t < tokens; ++t) {
    float* w = weights + static_cast<std::size_t>(t) * rollouts;
    if (frozen && t > 0) {
      std::copy_n(w - rollouts, rollouts, w);
      continue;
    }
    float top = -std::numeric_limits<float>::infinity();
    for (int b = 0; b < rollouts; ++b) {
      running[b] += log_lik[static_cast<std::size_t>(t) * rollouts + b];
      top = std::max(top, running[b]);
    }
    float sum = 0.0f;
    for (int b = 0; b < rollouts; ++b) {
      w[b] = std::isfinite(top) ? std::exp(running[b] - top) : 1.0f;
      sum += w[b];
    }
    for (int b = 0; b < rollouts; ++b) w[b] /= sum;
  }
}

// Mixture weights of every agent of group g into s.weights [agents, tokens, rollouts].
void InteractionStage::Impl::weights_for_group(int g, Scratch& s) const {
  const auto& out = sampler->output();
  for (int a = 1; a < agents; ++a) {
    mixture_weights(&out.log_lik[out.token_index(g, a, 0, 0)], tokens, rollouts,
                    method == Method::kPassive, s.running.data(),
                    &s.weights[static_cast<std::size_t>(a) * tokens * rollouts]);
  }
}

void InteractionStage::Impl::gather_ego(const SampleView& v, int unit, int k, Scratch& s) const {
  const int b = unit_begin[unit], e = unit_end[unit];
  const std::size_t row = static_cast<std::size_t>(k) * v.stride;
  for (int j = b; j < e; ++j) {
    const int i = order[j];
    // One heading read, so that the compiler forms both from one sincosf
    // (glibc's, bit for bit the cosf and sinf results).
    const float h = v.heading[row + i];
    s.ex[j - b] = v.x[row + i];
    s.ey[j - b] = v.y[row + i];
    s.ec[j - b] = std::cos(h);
    s.es[j - b] = std::sin(h);
  }
}

// The mixture of agent a at 0.1 s step k (1-based) of group g into m.
void InteractionStage::Impl::mixture_at(int g, int a, int k, const Scratch& s, Scratch& m) const {
  const auto& out = sampler->output();
  const std::size_t at = out.pose_index(g, a, k - 1, 0);
  const float* w =
      &s.weights[(static_cast<std::size_t>(a) * tokens + (k - 1) / kStepsPerToken) * rollouts];
  for (int b = 0; b < rollouts; ++b) {
    const float h = out.heading[at + b];  // one sincosf, as in gather_ego
    m.mx[b] = out.x[at + b];
    m.my[b] = out.y[at + b];
    m.mc[b] = std::cos(h);
    m.ms[b] = std::sin(h);
    m.mw[b] = w[b];
  }
}

// Monte Carlo alternative: draws of the agent's position from its mixture
// (Philox, keyed by cycle, unit, agent and step), each tested against the
// exact union of pair disks of every sample.
void InteractionStage::Impl::monte_carlo(int g, int a, int k, int n, Scratch& s,
                                         std::uint32_t unit) const {
  using Philox = r123::Philox4x32;
  const int draws = opt.risk.mc_draws;
  const kernels::RiskGeometry& geo = geometry_of(a);  // the agent's sigma
  const float r = geo.ego_radius + geo.agent_radius, r2 = r * r;
  const float reach2 = mc_reach2;  // farther pairs cannot touch (setup)
  for (int i = 0; i < n; ++i) s.p[i] = 0.0f;
  Philox::key_type key = {
      {static_cast<std::uint32_t>(opt.mppi.seed), static_cast<std::uint32_t>(opt.mppi.seed >> 32)}};
  for (int d = 0; d < draws; ++d) {
    Philox::ctr_type ctr = {{static_cast<std::uint32_t>(d),
                             static_cast<std::uint32_t>((unit << 16) ^ (a << 8) ^ k),
                             static_cast<std::uint32_t>(cycle), 0x6d63u}};
    const auto bits = Philox()(ctr, key);
    const float u0 = static_cast<float>(bits[0] >> 8) * 0x1p-24f;
    int b = 0;
    float acc = s.mw[0];
    while (b + 1 < rollouts && u0 >= acc) acc += s.mw[++b];
    const float u1 = (static_cast<float>(bits[1] >> 8) + 1.0f) * 0x1p-24f;
    const float u2 = static_cast<float>(bits[2] >> 8) * 0x1p-24f;
    const float rad = static_cast<float>(geo.sigma) * std::sqrt(-2.0f * std::log(u1));
    const float px = s.mx[b] + rad * std::cos(6.2831853f * u2);
    const float py = s.my[b] + rad * std::sin(6.2831853f * u2);
    for (int i = 0; i < n; ++i) {
      const float fx = px - s.ex[i], fy = py - s.ey[i];
      if (fx * fx + fy * fy > reach2) continue;
      bool hit = false;
      for (int c = 0; c < geo.agent_circles && !hit; ++c) {
        const float ax = px + geo.agent_offsets[c] * s.mc[b];
        const float ay = py + geo.agent_offsets[c] * s.ms[b];
        for (int e = 0; e < geo.ego_circles && !hit; ++e) {
          const float dx = ax - (s.ex[i] + geo.ego_offsets[e] * s.ec[i]);
          const float dy = ay - (s.ey[i] + geo.ego_offsets[e] * s.es[i]);
          hit = dx * dx + dy * dy <= r2;
        }
      }
      s.p[i] += hit ? 1.0f : 0.0f;
    }
  }
  const float inv = 1.0f / static_cast<float>(draws);
  for (int i = 0; i < n; ++i) {
    s.p[i] *= inv;
    s.survival[i] *= 1.0f - s.p[i];
  }
}

// The flagged agent a's constant-velocity path at step k as one more
// collision term of the n ego poses in s (planner/ood.hpp), analytic under
// either estimator. With the unwidened sigma: the path is one definite
// hypothesis, and a sigma x3 spread around it would put a waiting ego
// beside the passing lane at risk whatever it does.
void InteractionStage::Impl::worst_case_term(int a, int k, int n, Scratch& s) const {
  float wx, wy, wc, ws, one = 1.0f;
  worst_case.pose_at(a, k * opt.mppi.dt, &wx, &wy, &wc, &ws);
  kernels->mixture_risk(geometry, s.ex.data(), s.ey.data(), s.ec.data(), s.es.data(), n, &wx, &wy,
                        &wc, &ws, &one, 1, s.p.data(), s.survival.data());
}

void InteractionStage::risk(int unit, const SampleView& v, float* risk_cost) {
  Impl& m = *impl_;
  const int g = m.unit_grp[unit];
  if (g < 0 || g >= m.active || !m.sampler_status) return;
  Impl::Scratch& s = m.scratch[unit];
  const int n = m.unit_end[unit] - m.unit_begin[unit];
  if (n <= 0) return;
  m.weights_for_group(g, s);
  const float w_soft = static_cast<float>(m.opt.risk.w_soft);
  const float w_hard = static_cast<float>(m.opt.risk.w_hard);
  const float delta = static_cast<float>(m.opt.risk.threshold);
  const bool mc = m.opt.risk.estimator == RiskEstimator::kMonteCarlo;
  const auto& sim = m.sampler->output().simulated;
  for (int i = 0; i < n; ++i) s.cost[i] = 0.0f;
  for (int k = 1; k <= m.steps; ++k) {
    m.gather_ego(v, unit, k, s);
    for (int i = 0; i < n; ++i) s.survival[i] = 1.0f;
    for (int a = 1; a < m.agents; ++a) {
      if (!sim[a]) continue;
      m.mixture_at(g, a, k, s, s);
      if (mc) {
        m.monte_carlo(g, a, k, n, s, static_cast<std::uint32_t>(unit));
      } else {
        m.kernels->mixture_risk(m.geometry_of(a), s.ex.data(), s.ey.data(), s.ec.data(),
                                s.es.data(), n, s.mx.data(), s.my.data(), s.mc.data(), s.ms.data(),
                                s.mw.data(), m.rollouts, s.p.data(), s.survival.data());
      }
      s.evaluations += static_cast<double>(n) * m.rollouts;
      if (m.scores_worst_case(a)) {
        m.worst_case_term(a, k, n, s);
        s.evaluations += static_cast<double>(n);
      }
    }
    for (int i = 0; i < n; ++i) {
      const float p = 1.0f - s.survival[i];
      s.cost[i] += w_soft * p + (p > delta ? w_hard : 0.0f);
    }
  }
  for (int j = 0; j < n; ++j) risk_cost[m.order[m.unit_begin[unit] + j]] += s.cost[j];
}

}  // namespace aimppi::detail
