// Test oracle: docs/model_spec.md §4-§7 written as literally as possible, in
// double precision, over a whole token sequence at once (the teacher-forced
// pass): no caches, no batching, edge keys and values projected per edge.
// The engine's step-by-step rollout must reproduce its logits.
#pragma once

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "engine/map_tokens.hpp"
#include "engine/model_weights.hpp"
#include "engine/tokens.hpp"

namespace aimppi::engine::test {

struct ReferenceInput {
  int agents = 0, steps = 0;        // A, T
  std::vector<int> tokens;          // [T, A]
  std::vector<Pose> poses;          // [T, A] pose at the end of token t
  std::vector<std::uint8_t> valid;  // [T, A]
  std::vector<MapSegment> map;
};

class Reference {
  using Vec = std::vector<double>;

 public:
  explicit Reference(const Model& m) : m_(m), a_(m.arch()), w_(m.weights()) {}

  // Logits [T, A, V].
  std::vector<double> logits(const ReferenceInput& in) const {
    const int A = in.agents, T = in.steps, d = a_.d;
    auto at = [&](int t, int i) { return static_cast<std::size_t>(t) * A + i; };
    std::vector<Vec> x(static_cast<std::size_t>(T) * A);
    for (int t = 0; t < T; ++t) {
      for (int i = 0; i < A; ++i) {
        const Pose p = in.poses[at(t, i)];
        double dx = 0, dy = 0;
        if (t > 0 && in.valid[at(t, i)] && in.valid[at(t - 1, i)]) {
          dx = p.x - in.poses[at(t - 1, i)].x;
          dy = p.y - in.poses[at(t - 1, i)].y;
        }
        const double r = std::hypot(dx, dy);
        const double al = r < 1e-3
                              ? 0.0
                              : std::atan2(-std::sin(p.heading) * dx + std::cos(p.heading) * dy,
                                           std::cos(p.heading) * dx + std::sin(p.heading) * dy);
        const Vec motion = {r / 5.0, std::cos(al), std::sin(al)};
        Vec h = relu(linear(w_.motion1_w, w_.motion1_b, motion, d));
        Vec e = linear(w_.motion2_w, w_.motion2_b, h, d);
        for (int k = 0; k < d; ++k) {
          e[k] +=
              w_.token_table[in.tokens[at(t, i)] * d + k] + w_.ego_table[(i == 0 ? 1 : 0) * d + k];
        }
        x[at(t, i)] = e;
      }
    }
    std::vector<Vec> m(in.map.size());
    for (std::size_t j = 0; j < in.map.size(); ++j) {
      const MapSegment& s = in.map[j];
      Vec f(s.features, s.features + 4);
      m[j] = linear(w_.map2_w, w_.map2_b, relu(linear(w_.map1_w, w_.map1_b, f, d)), d);
      for (int k = 0; k < d; ++k) m[j][k] += w_.type_table[s.type * d + k];
    }
    for (int l = 0; l < a_.layers; ++l) {
      const LayerWeights& lw = w_.layers[l];
      // Temporal block.
      {
        std::vector<Vec> nx = x;
        for (int t = 0; t < T; ++t) {
          for (int i = 0; i < A; ++i) {
            std::vector<Source> src;
            if (in.valid[at(t, i)]) {
              for (int tau = 0; tau < a_.window && t - tau >= 0; ++tau) {
                if (!in.valid[at(t - tau, i)]) continue;
                src.push_back(
                    {layer_norm(x[at(t - tau, i)], lw.temporal.ln_dst_w, lw.temporal.ln_dst_b),
                     edge(in.poses[at(t, i)], in.poses[at(t - tau, i)], tau)});
              }
            }
            nx[at(t, i)] = block(lw.temporal, x[at(t, i)], src);
          }
        }
        x = nx;
      }
      // Map block.
      {
        std::vector<Vec> nx = x;
        for (int t = 0; t < T; ++t) {
          for (int i = 0; i < A; ++i) {
            std::vector<Source> src;
            const Pose p = in.poses[at(t, i)];
            if (in.valid[at(t, i)]) {
              std::vector<std::pair<double, int>> cand;
              for (std::size_t j = 0; j < in.map.size(); ++j) {
                const float ddx = p.x - in.map[j].mid_x, ddy = p.y - in.map[j].mid_y;
                const float d2 = ddx * ddx + ddy * ddy;  // float, as both implementations select
                if (d2 <= a_.map_radius * a_.map_radius) cand.push_back({d2, static_cast<int>(j)});
              }
              std::stable_sort(cand.begin(), cand.end(),
                               [](auto& u, auto& v) { return u.first < v.first; });
              for (int c = 0; c < std::min<int>(a_.map_neighbours, cand.size()); ++c) {
                const MapSegment& s = in.map[cand[c].second];
                src.push_back({layer_norm(m[cand[c].second], lw.map.ln_src_w, lw.map.ln_src_b),
                               edge(p, {s.x, s.y, s.heading}, 0)});
              }
            }
            nx[at(t, i)] = block(lw.map, x[at(t, i)], src);
          }
        }
        x = nx;
      }
      // Agent block.
      {
        std::vector<Vec> nx = x;
        for (int t = 0; t < T; ++t) {
          for (int i = 0; i < A; ++i) {
            std::vector<Source> src;
            const Pose p = in.poses[at(t, i)];
            if (in.valid[at(t, i)]) {
              std::vector<std::pair<double, int>> cand;
              for (int j = 0; j < A; ++j) {
                if (j == i || !in.valid[at(t, j)]) continue;
                const float ddx = in.poses[at(t, j)].x - p.x, ddy = in.poses[at(t, j)].y - p.y;
                const float d2 = ddx * ddx + ddy * ddy;
                if (d2 <= a_.agent_radius * a_.agent_radius) cand.push_back({d2, j});
              }
              std::stable_sort(cand.begin(), cand.end(),
                               [](auto& u, auto& v) { return u.first < v.first; });
              for (int c = 0; c < std::min<int>(a_.agent_neighbours, cand.size()); ++c) {
                const int j = cand[c].second;
                src.push_back({layer_norm(x[at(t, j)], lw.agent.ln_dst_w, lw.agent.ln_dst_b),
                               edge(p, in.poses[at(t, j)], 0)});
              }
            }
            nx[at(t, i)] = block(lw.agent, x[at(t, i)], src);
          }
        }
        x = nx;
      }
      for (Vec& v : x) {
        const Vec h =
            relu(linear(lw.ffn1_w, lw.ffn1_b, layer_norm(v, lw.ffn_ln_w, lw.ffn_ln_b), a_.ffn));
        const Vec o = linear(lw.ffn2_w, lw.ffn2_b, h, d);
        for (int k = 0; k < d; ++k) v[k] += o[k];
      }
    }
    std::vector<double> out;
    for (const Vec& v : x) {
      const Vec lg =
          linear(w_.head_w, w_.head_b, layer_norm(v, w_.head_ln_w, w_.head_ln_b), a_.vocab);
      out.insert(out.end(), lg.begin(), lg.end());
    }
    return out;
  }

 private:
  struct Source {
    Vec sn, e;
  };

  static Vec relu(Vec v) {
    for (double& x : v) x = std::max(0.0, x);
    return v;
  }
  // W [out, in] row-major.
  Vec linear(const float* w, const float* b, const Vec& x, int out) const {
    const int in = static_cast<int>(x.size());
    Vec y(out);
    for (int r = 0; r < out; ++r) {
      double s = b ? b[r] : 0.0;
      for (int c = 0; c < in; ++c) s += static_cast<double>(w[r * in + c]) * x[c];
      y[r] = s;
    }
    return y;
  }
  Vec layer_norm(const Vec& x, const float* g, const float* b) const {
    const double n = static_cast<double>(x.size());
    const double mean = std::accumulate(x.begin(), x.end(), 0.0) / n;
    double var = 0;
    for (double v : x) var += (v - mean) * (v - mean);
    var /= n;
    Vec y(x.size());
    for (std::size_t k = 0; k < x.size(); ++k)
      y[k] = (x[k] - mean) / std::sqrt(var + 1e-5) * g[k] + b[k];
    return y;
  }
  Vec edge(Pose dst, Pose src, int tau) const {
    const double dx = src.x - dst.x, dy = src.y - dst.y, r = std::hypot(dx, dy);
    const double th = dst.heading;
    const double al = r < 1e-3 ? 0.0
                               : std::atan2(-std::sin(th) * dx + std::cos(th) * dy,
                                            std::cos(th) * dx + std::sin(th) * dy);
    const double be = static_cast<double>(src.heading) - th;
    const Vec f = {r / 20.0,     std::cos(al), std::sin(al),
                   std::cos(be), std::sin(be), static_cast<double>(tau) / a_.window};
    return relu(linear(w_.edge_w, w_.edge_b, f, a_.edge_hidden));
  }
  Vec block(const BlockWeights& b, const Vec& x, const std::vector<Source>& src) const {
    const int d = a_.d, H = a_.heads, dh = d / H;
    const Vec xn = layer_norm(x, b.ln_dst_w, b.ln_dst_b);
    const Vec q = linear(b.q_w, b.q_b, xn, d);
    Vec agg(d, 0.0);
    if (!src.empty()) {
      std::vector<Vec> k, v;
      for (const Source& s : src) {
        Vec kk = linear(b.k_w, b.k_b, s.sn, d), ke = linear(b.ke_w, nullptr, s.e, d);
        Vec vv = linear(b.v_w, b.v_b, s.sn, d), ve = linear(b.ve_w, nullptr, s.e, d);
        for (int r = 0; r < d; ++r) kk[r] += ke[r], vv[r] += ve[r];
        k.push_back(kk);
        v.push_back(vv);
      }
      for (int h = 0; h < H; ++h) {
        Vec sc(src.size());
        for (std::size_t j = 0; j < src.size(); ++j) {
          double s = 0;
          for (int r = h * dh; r < (h + 1) * dh; ++r) s += q[r] * k[j][r];
          sc[j] = s / std::sqrt(static_cast<double>(dh));
        }
        const double mx = *std::max_element(sc.begin(), sc.end());
        double z = 0;
        for (double& s : sc) z += (s = std::exp(s - mx));
        for (std::size_t j = 0; j < src.size(); ++j) {
          for (int r = h * dh; r < (h + 1) * dh; ++r) agg[r] += sc[j] / z * v[j][r];
        }
      }
    }
    Vec cat = agg;
    cat.insert(cat.end(), xn.begin(), xn.end());
    Vec g = linear(b.gate_w, b.gate_b, cat, d);
    for (int r = 0; r < d; ++r) g[r] = agg[r] / (1.0 + std::exp(-g[r]));
    const Vec o = linear(b.out_w, b.out_b, g, d);
    Vec y = x;
    for (int r = 0; r < d; ++r) y[r] += o[r];
    return y;
  }

  const Model& m_;
  const ModelArch& a_;
  const ModelWeights& w_;
};

}  // namespace aimppi::engine::test
