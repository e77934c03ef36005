// The interaction stage's diagnostics of the chosen plan: range flags,
// cluster sizes, counted FLOPs, the collision profile (each agent with the
// geometry the risk stage used) and its risk cost, and the agents' intents.
#include <algorithm>
#include <cmath>
#include <limits>

#include "planner/interaction.hpp"
#include "planner/interaction_impl.hpp"

namespace aimppi::detail {

void InteractionStage::diagnose(const ChosenPath& plan, const float* weights, int samples,
                                Diagnostics& d) {
  Impl& m = *impl_;
  const float *px = plan.x, *py = plan.y, *ph = plan.heading;
  d.overlapping_agents = m.overlapping;
  report_ranges(m.range_check, m.ood, d);
  d.clusters = m.active;
  std::fill(d.cluster_sizes.begin(), d.cluster_sizes.end(), 0);
  if (uses_clusters(m.method)) {
    const int n = std::min(m.active, static_cast<int>(d.cluster_sizes.size()));
    for (int g = 0; g < n; ++g) d.cluster_sizes[g] = m.kmeans.size(g);
  } else if (!d.cluster_sizes.empty()) {
    d.cluster_sizes[0] = samples;  // one group shared by every sample
  }
  d.counted_flops = m.sampler->counted_flops();
  // Risk terms: per (sample, step, agent, component) the circle-pair
  // distances (5 FLOP each: 2 sub, 1 mul, 1 fma, 1 min), the square root
  // and scaling (2), the probability (table: floor, 2 loads, lerp = 4;
  // quadrature: 20 nodes of ~80 FLOP) and the weighted sum (2).
  const double per_term = 5.0 * m.geometry.ego_circles * m.geometry.agent_circles + 8.0 +
                          (m.geometry.table != nullptr ? 0.0 : 1600.0);
  double terms = 0.0;
  for (const auto& sc : m.scratch) terms += sc.evaluations;
  d.counted_risk_flops = m.opt.risk.estimator == RiskEstimator::kAnalytic ? terms * per_term : 0.0;
  d.intent_count = 0;
  std::fill(d.collision_profile.begin(), d.collision_profile.end(), 0.0);
  d.chosen.risk = 0.0;
  if (!m.sampler_status) return;
  // The group carrying the most importance weight.
  int best = 0;
  if (uses_clusters(m.method)) {
    double best_mass = -1.0;
    for (int g = 0; g < m.active; ++g) {
      double mass = 0.0;
      for (int j = m.kmeans.begin(g); j < m.kmeans.end(g); ++j) mass += weights[m.order[j]];
      if (mass > best_mass) {
        best_mass = mass;
        best = g;
      }
    }
  }
  Impl::Scratch& s = m.diag;
  m.weights_for_group(best, s);
  const auto& out = m.sampler->output();
  // Collision profile of the plan itself.
  for (int k = 1; k <= m.steps; ++k) {
    s.ex[0] = px[k];
    s.ey[0] = py[k];
    s.ec[0] = std::cos(ph[k]);
    s.es[0] = std::sin(ph[k]);
    s.survival[0] = 1.0f;
    for (int a = 1; a < m.agents; ++a) {
      if (!out.simulated[a]) continue;
      m.mixture_at(best, a, k, s, s);
      m.kernels->mixture_risk(m.geometry_of(a), s.ex.data(), s.ey.data(), s.ec.data(), s.es.data(),
                              1, s.mx.data(), s.my.data(), s.mc.data(), s.ms.data(), s.mw.data(),
                              m.rollouts, s.p.data(), s.survival.data());
      if (m.scores_worst_case(a)) m.worst_case_term(a, k, 1, s);
    }
    d.collision_profile[k - 1] = 1.0 - s.survival[0];
  }
  // The plan's risk cost (paper eq. 13), as the samples were charged.
  for (double p : d.collision_profile) {
    d.chosen.risk += m.opt.risk.w_soft * p + (p > m.opt.risk.threshold ? m.opt.risk.w_hard : 0.0);
  }
  // Intents: in each rollout, the nearest approach between the plan's and
  // the agent's paths (any two times, the first nearest in plan-step then
  // agent-step order); within reach, the one that gets there first passes
  // first. The rollouts are the inner loop (contiguous in the output).
  const float reach = m.geometry.ego_radius + m.geometry.agent_radius;
  const float off = static_cast<float>(m.center_offset);
  for (int i = 0; i <= m.steps; ++i) {
    m.plan_cx[i] = px[i] + off * std::cos(ph[i]);
    m.plan_cy[i] = py[i] + off * std::sin(ph[i]);
  }
  const int rollouts = m.rollouts, agent_steps = kStepsPerToken * m.tokens;
  float* near_d2 = m.near_d2.data();
  int* near_plan = m.near_plan.data();
  int* near_agent = m.near_agent.data();
  for (int a = 1; a < m.agents; ++a) {
    AgentIntent in;
    in.id = m.agent_id[a];
    in.ood = m.agent_ood[a];
    const float* w_final =
        &s.weights[(static_cast<std::size_t>(a) * m.tokens + (m.tokens - 1)) * m.rollouts];
    for (int b = 0; b < rollouts; ++b) {
      near_d2[b] = std::numeric_limits<float>::infinity();
      near_plan[b] = near_agent[b] = 0;
    }
    for (int i = 0; i <= m.steps; ++i) {
      const float ex = m.plan_cx[i], ey = m.plan_cy[i];
      for (int j = 0; j < agent_steps; ++j) {
        const std::size_t at = out.pose_index(best, a, j, 0);
        const float* xs = &out.x[at];
        const float* ys = &out.y[at];
        for (int b = 0; b < rollouts; ++b) {
          const float dx = xs[b] - ex, dy = ys[b] - ey;
          const float d2 = dx * dx + dy * dy;
          if (d2 < near_d2[b]) {
            near_d2[b] = d2;
            near_plan[b] = i;
            near_agent[b] = j + 1;
          }
        }
      }
    }
    for (int b = 0; b < rollouts; ++b) {
      if (near_d2[b] > reach * reach) {
        in.p_no_conflict += w_final[b];
      } else if (near_plan[b] <= near_agent[b]) {
        in.p_yield += w_final[b];
      } else {
        in.p_proceed += w_final[b];
      }
    }
    d.intents[d.intent_count++] = in;
  }
}

}  // namespace aimppi::detail
