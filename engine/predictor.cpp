#include "engine/predictor.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "engine/nearest_insert.hpp"

namespace aimppi::engine {
namespace {

// Block kinds, in the order of a layer; the agent block (2) is the remaining case.
constexpr int kTemporal = 0, kMap = 1;

// Edge features f (spec §5) of a source pose relative to a destination pose
// (x, y, cos, sin): cos/sin of alpha and beta come from the rotated offset
// and the poses' cos/sin (the same values as cos(atan2(..)) and
// cos(theta_j - theta_i), without trigonometry per edge).
inline void edge_feature(float xi, float yi, float ci, float si, float xj, float yj, float cj,
                         float sj, float tau_over_window, float* f) {
  const float ddx = xj - xi, ddy = yj - yi;
  const float r = std::sqrt(ddx * ddx + ddy * ddy);
  float ca = 1.0f, sa = 0.0f;
  if (r >= 1e-3f) {
    const float u = ci * ddx + si * ddy, v = -si * ddx + ci * ddy;
    const float rr = std::sqrt(u * u + v * v);
    ca = u / rr;
    sa = v / rr;
  }
  f[0] = r / 20.0f;
  f[1] = ca;
  f[2] = sa;
  f[3] = cj * ci + sj * si;
  f[4] = sj * ci - cj * si;
  f[5] = tau_over_window;
}

template <typename T>
void resize(Buffer<T>& b, std::size_t n) {
  b.assign(n, T{});
}

}  // namespace

void MapCache::allocate(const ModelArch& a, int max_segments) {
  capacity = max_segments;
  const std::size_t s = static_cast<std::size_t>(std::max(1, max_segments));
  for (Buffer<float>* b : {&x, &y, &cos_h, &sin_h, &mid_x, &mid_y}) resize(*b, s);
  resize(features, s * kMapFeatures);
  resize(m, s * a.d);
  resize(mn, s * a.d);
  resize(tmp, s * a.d);
  resize(keys, static_cast<std::size_t>(a.layers) * s * a.d);
  resize(values, static_cast<std::size_t>(a.layers) * s * a.d);
}

void Workspace::allocate(const ModelArch& a, int max_rows, int max_segments) {
  capacity = max_rows;
  const std::size_t r = static_cast<std::size_t>(std::max(1, max_rows));
  const std::size_t d = a.d, w = a.window;
  for (Buffer<float>* b : {&px, &py, &ph, &pc, &ps, &dx, &dy}) resize(*b, r);
  resize(token, r);
  resize(valid, r);
  resize(ego, r);
  ring_step.assign(w, -1);
  for (Buffer<float>* b : {&rpx, &rpy, &rpc, &rps, &rph}) resize(*b, w * r);
  resize(rvalid, w * r);
  resize(ring_k, a.layers * w * r * d);
  resize(ring_v, a.layers * w * r * d);
  resize(motion, r * kMotionFeatures);
  for (Buffer<float>* b : {&x, &xn, &agg, &z}) resize(*b, r * d);
  resize(hidden, r * std::max(a.d, a.ffn));
  resize(proj, r * 4 * d);
  resize(logits, r * a.vocab);
  const int caps[3] = {a.window, a.map_neighbours, a.agent_neighbours};
  Edges* e[3] = {&temporal, &map, &agent};
  for (int i = 0; i < 3; ++i) {
    const std::size_t c = static_cast<std::size_t>(std::max(1, caps[i]));
    e[i]->max_sources = caps[i];
    resize(e[i]->sources, r * c);
    resize(e[i]->counts, r);
    resize(e[i]->features, r * c * kEdgeFeatures);
    resize(e[i]->encoded, r * c * a.edge_hidden);
  }
  resize(dist, static_cast<std::size_t>(std::max(1, max_segments)));
  const int max_src = std::max({a.window, a.map_neighbours, a.agent_neighbours, 1});
  resize(scratch, attention_scratch_floats(a.heads, max_src));
  resize(qe, r * a.heads * a.edge_hidden);
  resize(ebar, r * a.heads * a.edge_hidden);
  resize(sel_dist, max_src);
  flops = 0.0;
}

Status Predictor::init(const Model& model, std::string_view isa, bool bf16) {
  if (!model.loaded()) return Status(StatusCode::kModelError, "predictor: the model is not loaded");
  model_ = &model;
  k_ = isa.empty() ? &best_dense_kernels() : find_dense_kernels(isa);
  if (k_ == nullptr) {
    return Status::format(StatusCode::kInvalidOption,
                          "engine isa = '%.20s': not compiled in or not supported by this CPU",
                          std::string(isa).c_str());
  }
  const ModelArch& a = model.arch();
  const ModelWeights& w = model.weights();
  if (Status s = Vocabulary::create(w.vocab_poses, a.vocab, a.token_box_length, a.token_box_width,
                                    &vocab_);
      !s) {
    return s;
  }
  const int d = a.d, eh = a.edge_hidden;
  blocks_.assign(static_cast<std::size_t>(a.layers) * 3, Block{});
  for (int l = 0; l < a.layers; ++l) {
    const BlockWeights* bw[3] = {&w.layers[l].temporal, &w.layers[l].map, &w.layers[l].agent};
    for (int kind = 0; kind < 3; ++kind) {
      Block& b = blocks_[l * 3 + kind];
      const BlockWeights& src = *bw[kind];
      b.w = &src;
      // Rows of the stacked projection: q, k, v (self blocks only), gate-xn.
      const float* parts_w[3] = {src.q_w, src.k_w, src.v_w};
      const float* parts_b[3] = {src.q_b, src.k_b, src.v_b};
      const int nparts = kind == kMap ? 1 : 3;
      b.proj = (nparts + 1) * d;
      resize(b.wcat, static_cast<std::size_t>(b.proj) * d);
      resize(b.bcat, b.proj);
      for (int p = 0; p < nparts; ++p) {
        std::memcpy(&b.wcat[static_cast<std::size_t>(p) * d * d], parts_w[p],
                    sizeof(float) * d * d);
        std::memcpy(&b.bcat[static_cast<std::size_t>(p) * d], parts_b[p], sizeof(float) * d);
      }
      resize(b.wga, static_cast<std::size_t>(d) * d);
      for (int r = 0; r < d; ++r) {
        const float* g = src.gate_w + static_cast<std::size_t>(r) * 2 * d;
        std::memcpy(&b.wga[static_cast<std::size_t>(r) * d], g, sizeof(float) * d);
        std::memcpy(&b.wcat[(static_cast<std::size_t>(nparts) * d + r) * d], g + d,
                    sizeof(float) * d);
      }
      std::memcpy(&b.bcat[static_cast<std::size_t>(nparts) * d], src.gate_b, sizeof(float) * d);
      const int dh = a.head_dim();
      resize(b.ke_wt, static_cast<std::size_t>(eh) * d);
      for (int r = 0; r < d; ++r) {
        const int h = r / dh, rr = r % dh;
        for (int c = 0; c < eh; ++c) {
          b.ke_wt[(static_cast<std::size_t>(h) * eh + c) * dh + rr] = src.ke_w[r * eh + c];
        }
      }
      if (dh == 16 && eh == 16) {
        // The attention's per-head 16 x 16 products read their weights as
        // [in][out] rows (dense_impl.hpp, product16).
        const int heads = a.heads;
        resize(b.ke_t16, static_cast<std::size_t>(heads) * 256);
        resize(b.ve_t16, static_cast<std::size_t>(heads) * 256);
        for (int h = 0; h < heads; ++h) {
          for (int k = 0; k < 16; ++k) {
            for (int c = 0; c < 16; ++c) {
              const std::size_t at = static_cast<std::size_t>(h) * 256 + k * 16 + c;
              b.ke_t16[at] = b.ke_wt[static_cast<std::size_t>(h) * 256 + c * 16 + k];
              b.ve_t16[at] = src.ve_w[(static_cast<std::size_t>(h) * 16 + c) * 16 + k];
            }
          }
        }
      }
    }
  }
  // Packed copies of the products' weights (inputs of 16 or more; the 3-
  // and 4-feature input layers stay with `linear`: negligible work, raw
  // features). bf16 only beside the AVX-512 dense kernels (the instructions
  // extend AVX-512): with the baseline or AVX2 kernels chosen, or without
  // AVX512_BF16, the products stay float32, packed where the kernels have
  // packed_linear.
  bf_ = bf16 && std::string_view(k_->isa) == "avx512" ? find_bf16_linear() : nullptr;
  const bool f32_packed = bf_ == nullptr && k_->packed_linear != nullptr;
  ffn1_pk_.assign(a.layers, Packed{});
  ffn2_pk_.assign(a.layers, Packed{});
  motion2_pk_ = map2_pk_ = head_pk_ = Packed{};
  if (bf_ != nullptr || f32_packed) {
    auto pack = [&](const float* src, int out, int in, Packed* dst) {
      if (bf_ != nullptr) {
        dst->bf16.assign(bf16_packed_elements(out, in), 0);
        pack_bf16_weights(src, out, in, dst->bf16.data());
      } else {
        dst->f32.assign(f32_packed_elements(out, in), 0.0f);
        pack_f32_weights(src, out, in, dst->f32.data());
      }
    };
    for (int l = 0; l < a.layers; ++l) {
      for (int kind = 0; kind < 3; ++kind) {
        Block& b = blocks_[l * 3 + kind];
        pack(b.wcat.data(), b.proj, d, &b.wcat_pk);
        pack(b.wga.data(), d, d, &b.wga_pk);
        pack(b.w->out_w, d, d, &b.out_pk);
        if (kind == kMap) {
          pack(b.w->k_w, d, d, &b.k_pk);
          pack(b.w->v_w, d, d, &b.v_pk);
        }
      }
      pack(w.layers[l].ffn1_w, a.ffn, d, &ffn1_pk_[l]);
      pack(w.layers[l].ffn2_w, d, a.ffn, &ffn2_pk_[l]);
    }
    pack(w.motion2_w, d, d, &motion2_pk_);
    pack(w.map2_w, d, d, &map2_pk_);
    pack(w.head_w, a.vocab, d, &head_pk_);
  }
  resize(edge_wt_, static_cast<std::size_t>(kEdgeFeatures) * eh);
  for (int c = 0; c < eh; ++c) {
    for (int q = 0; q < kEdgeFeatures; ++q) edge_wt_[q * eh + c] = w.edge_w[c * kEdgeFeatures + q];
  }
  return Status::ok();
}

double Predictor::encode_map(const MapSegment* seg, int count, MapCache* c) const {
  const ModelArch& a = arch();
  const ModelWeights& w = model_->weights();
  const int d = a.d;
  c->segments = count;
  for (int j = 0; j < count; ++j) {
    c->x[j] = seg[j].x;
    c->y[j] = seg[j].y;
    c->cos_h[j] = std::cos(seg[j].heading);
    c->sin_h[j] = std::sin(seg[j].heading);
    c->mid_x[j] = seg[j].mid_x;
    c->mid_y[j] = seg[j].mid_y;
    std::memcpy(&c->features[j * kMapFeatures], seg[j].features, sizeof(float) * kMapFeatures);
  }
  if (count == 0) return 0.0;
  k_->linear(c->features.data(), kMapFeatures, count, kMapFeatures, w.map1_w, w.map1_b, d,
             c->tmp.data(), d, LinearMode::kSetRelu);
  linear(c->tmp.data(), d, count, d, w.map2_w, map2_pk_, w.map2_b, d, c->m.data(), d,
         LinearMode::kSet);
  for (int j = 0; j < count; ++j) {
    const float* t = w.type_table + static_cast<std::size_t>(seg[j].type) * d;
    float* mj = &c->m[static_cast<std::size_t>(j) * d];
    for (int k = 0; k < d; ++k) mj[k] += t[k];
  }
  const std::size_t layer_stride = static_cast<std::size_t>(c->capacity) * d;
  for (int l = 0; l < a.layers; ++l) {
    const BlockWeights& b = w.layers[l].map;
    const Block& pb = blocks_[l * 3 + kMap];
    k_->layer_norm(c->m.data(), d, count, d, b.ln_src_w, b.ln_src_b, c->mn.data(), d);
    linear(c->mn.data(), d, count, d, b.k_w, pb.k_pk, b.k_b, d, &c->keys[l * layer_stride], d,
           LinearMode::kSet);
    linear(c->mn.data(), d, count, d, b.v_w, pb.v_pk, b.v_b, d, &c->values[l * layer_stride], d,
           LinearMode::kSet);
  }
  return 2.0 * count * (kMapFeatures * d + d * d) + a.layers * 4.0 * count * d * d;
}

void Predictor::edges(int step, const MapCache& map, Workspace* ws) const {
  const ModelArch& a = arch();
  const int n = ws->n, cap = ws->capacity, W = a.window;
  const float inv_w = 1.0f / static_cast<float>(W);
  const float map_r2 = a.map_radius * a.map_radius;
  const float agent_r2 = a.agent_radius * a.agent_radius;
  Workspace::Edges& te = ws->temporal;
  Workspace::Edges& me = ws->map;
  Workspace::Edges& ae = ws->agent;
  const int eh = a.edge_hidden;
  double edges = 0.0;
  for (int i = 0; i < n; ++i) {
    te.counts[i] = me.counts[i] = ae.counts[i] = 0;
    if (!ws->valid[i]) continue;
    const float xi = ws->px[i], yi = ws->py[i], ci = ws->pc[i], si = ws->ps[i];
    // Temporal: the agent's own valid steps t, t-1, .., t-window+1.
    {
      std::int32_t* src = &te.sources[static_cast<std::size_t>(i) * te.max_sources];
      float* f = &te.features[static_cast<std::size_t>(i) * te.max_sources * kEdgeFeatures];
      int cnt = 0;
      for (int tau = 0; tau < W && step - tau >= 0; ++tau) {
        const int slot = (step - tau) % W;
        const std::size_t k = static_cast<std::size_t>(slot) * cap + i;
        if (ws->ring_step[slot] != step - tau || !ws->rvalid[k]) continue;
        edge_feature(xi, yi, ci, si, ws->rpx[k], ws->rpy[k], ws->rpc[k], ws->rps[k],
                     static_cast<float>(tau) * inv_w, f + cnt * kEdgeFeatures);
        src[cnt++] = static_cast<std::int32_t>(k);
      }
      te.counts[i] = cnt;
    }
    // Map: nearest segment middles within map_radius.
    if (a.map_neighbours > 0 && map.segments > 0) {
      std::int32_t* src = &me.sources[static_cast<std::size_t>(i) * me.max_sources];
      float* f = &me.features[static_cast<std::size_t>(i) * me.max_sources * kEdgeFeatures];
      const int cnt = k_->nearest(map.mid_x.data(), map.mid_y.data(), map.segments, xi, yi, map_r2,
                                  a.map_neighbours, ws->dist.data(), ws->sel_dist.data(), src);
      for (int e = 0; e < cnt; ++e) {
        const int j = src[e];
        edge_feature(xi, yi, ci, si, map.x[j], map.y[j], map.cos_h[j], map.sin_h[j], 0.0f,
                     f + e * kEdgeFeatures);
      }
      me.counts[i] = cnt;
    }
    // Agents: other valid agents of the same rollout within agent_radius.
    if (a.agent_neighbours > 0) {
      std::int32_t* src = &ae.sources[static_cast<std::size_t>(i) * ae.max_sources];
      float* f = &ae.features[static_cast<std::size_t>(i) * ae.max_sources * kEdgeFeatures];
      const int base = i - i % ws->agents;
      int cnt = 0;
      for (int j = base; j < base + ws->agents; ++j) {
        if (j == i || !ws->valid[j]) continue;
        const float ddx = ws->px[j] - xi, ddy = ws->py[j] - yi;
        const float dj = ddx * ddx + ddy * ddy;
        if (dj <= agent_r2)
          cnt = insert_nearest(dj, j, cnt, a.agent_neighbours, ws->sel_dist.data(), src);
      }
      for (int e = 0; e < cnt; ++e) {
        const int j = src[e];
        edge_feature(xi, yi, ci, si, ws->px[j], ws->py[j], ws->pc[j], ws->ps[j], 0.0f,
                     f + e * kEdgeFeatures);
      }
      ae.counts[i] = cnt;
    }
    // The shared edge encoding e = ReLU(Linear(6 -> eh)(f)), once per edge.
    const ModelWeights& w = model_->weights();
    Workspace::Edges* all[3] = {&te, &me, &ae};
    for (Workspace::Edges* e : all) {
      const std::size_t off = static_cast<std::size_t>(i) * e->max_sources;
      k_->edge_encode(&e->features[off * kEdgeFeatures], e->counts[i], edge_wt_.data(), w.edge_b,
                      eh, &e->encoded[off * eh]);
      edges += e->counts[i];
    }
  }
  ws->flops += edges * 2.0 * kEdgeFeatures * eh;
}

void Predictor::attention_block(const Block& b, int layer, int kind, int slot, const MapCache& map,
                                Workspace* ws) const {
  const ModelArch& a = arch();
  const int n = ws->n, d = a.d, P = b.proj, cap = ws->capacity;
  const BlockWeights& w = *b.w;
  float* x = ws->x.data();
  float* xn = ws->xn.data();
  float* proj = ws->proj.data();
  float* z = ws->z.data();
  float* agg = ws->agg.data();
  // xn = LN_dst(x); proj = [q | k | v | gate-xn part + gate bias] (self
  // blocks) or [q | gate-xn part + gate bias] (map block): one product.
  norm_linear(x, n, w.ln_dst_w, w.ln_dst_b, xn, b.wcat.data(), b.wcat_pk, b.bcat.data(), P, proj, P,
              LinearMode::kSet);

  AttentionArgs at;
  at.n = n;
  at.heads = a.heads;
  at.head_dim = a.head_dim();
  at.edge_hidden = a.edge_hidden;
  at.q = proj;
  at.ld_q = P;
  at.ke_wt = b.ke_wt.data();
  at.ve_w = w.ve_w;
  at.ke_t16 = b.ke_t16.size() > 0 ? b.ke_t16.data() : nullptr;
  at.ve_t16 = b.ve_t16.size() > 0 ? b.ve_t16.data() : nullptr;
  at.qe = ws->qe.data();
  at.ebar = ws->ebar.data();
  at.agg = agg;
  at.ld_agg = d;
  at.scratch = ws->scratch.data();
  const Workspace::Edges* e = nullptr;
  if (kind == kTemporal) {
    // This step's keys and values enter the cache before attending: the
    // destination is its own source (tau = 0). Source index = slot * cap + row.
    const std::size_t layer_off = static_cast<std::size_t>(layer) * a.window * cap * d;
    float* rk = &ws->ring_k[layer_off];
    float* rv = &ws->ring_v[layer_off];
    for (int i = 0; i < n; ++i) {
      const std::size_t dst = (static_cast<std::size_t>(slot) * cap + i) * d;
      std::memcpy(rk + dst, proj + static_cast<std::size_t>(i) * P + d, sizeof(float) * d);
      std::memcpy(rv + dst, proj + static_cast<std::size_t>(i) * P + 2 * d, sizeof(float) * d);
    }
    at.keys = rk;
    at.values = rv;
    at.ld_kv = d;
    e = &ws->temporal;
  } else if (kind == kMap) {
    const std::size_t off = static_cast<std::size_t>(layer) * map.capacity * d;
    at.keys = &map.keys[off];
    at.values = &map.values[off];
    at.ld_kv = d;
    e = &ws->map;
  } else {
    at.keys = proj + d;
    at.values = proj + 2 * d;
    at.ld_kv = P;
    e = &ws->agent;
  }
  at.max_sources = e->max_sources;
  at.sources = e->sources.data();
  at.counts = e->counts.data();
  at.edges = e->encoded.data();
  k_->attention(at);

  // g = sigmoid(Wg [agg ; xn] + bg): the xn half is already in proj.
  const int gate_col = P - d;
  for (int i = 0; i < n; ++i) {
    std::memcpy(z + static_cast<std::size_t>(i) * d,
                proj + static_cast<std::size_t>(i) * P + gate_col, sizeof(float) * d);
  }
  linear(agg, d, n, d, b.wga.data(), b.wga_pk, nullptr, d, z, d, LinearMode::kAdd);
  k_->gate(z, d, agg, d, n, d);
  // x += Wo (g * agg) + bo.
  linear(z, d, n, d, w.out_w, b.out_pk, w.out_b, d, x, d, LinearMode::kAdd);

  double edges = 0.0;
  for (int i = 0; i < n; ++i) edges += e->counts[i];
  const double eh = a.edge_hidden;
  ws->flops += 2.0 * n * d * P + 4.0 * n * d * d + 4.0 * n * d * eh + edges * (4.0 * d + 4.0 * eh);
}

void Predictor::forward(int step, const MapCache& map, Workspace* ws) const {
  const ModelArch& a = arch();
  const ModelWeights& w = model_->weights();
  const int n = ws->n, d = a.d, cap = ws->capacity, W = a.window;
  const int slot = step % W;
  // The rows' current poses become the newest ring entry.
  ws->ring_step[slot] = step;
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(slot) * cap + i;
    ws->rpx[k] = ws->px[i];
    ws->rpy[k] = ws->py[i];
    ws->rph[k] = ws->ph[i];
    ws->rpc[k] = ws->pc[i];
    ws->rps[k] = ws->ps[i];
    ws->rvalid[k] = ws->valid[i];
  }
  edges(step, map, ws);

  // x0 = token_table[k] + Linear(ReLU(Linear(motion))) + ego_table[ego].
  float* mf = ws->motion.data();
  for (int i = 0; i < n; ++i) {
    const float ddx = ws->dx[i], ddy = ws->dy[i];
    const float r = std::sqrt(ddx * ddx + ddy * ddy);
    float ca = 1.0f, sa = 0.0f;
    if (r >= 1e-3f) {
      const float c = ws->pc[i], s = ws->ps[i];
      const float u = c * ddx + s * ddy, v = -s * ddx + c * ddy;
      const float rr = std::sqrt(u * u + v * v);
      ca = u / rr;
      sa = v / rr;
    }
    mf[i * 3] = r / 5.0f;
    mf[i * 3 + 1] = ca;
    mf[i * 3 + 2] = sa;
  }
  float* x = ws->x.data();
  float* h = ws->hidden.data();
  k_->linear(mf, kMotionFeatures, n, kMotionFeatures, w.motion1_w, w.motion1_b, d, h, d,
             LinearMode::kSetRelu);
  linear(h, d, n, d, w.motion2_w, motion2_pk_, w.motion2_b, d, x, d, LinearMode::kSet);
  for (int i = 0; i < n; ++i) {
    const float* t = w.token_table + static_cast<std::size_t>(ws->token[i]) * d;
    const float* g = w.ego_table + static_cast<std::size_t>(ws->ego[i] ? 1 : 0) * d;
    float* xi = x + static_cast<std::size_t>(i) * d;
    for (int k = 0; k < d; ++k) xi[k] += t[k] + g[k];
  }
  ws->flops += 2.0 * n * (kMotionFeatures * d + d * d);

  for (int l = 0; l < a.layers; ++l) {
    for (int kind = 0; kind < 3; ++kind) {
      attention_block(blocks_[l * 3 + kind], l, kind, slot, map, ws);
    }
    // x += Linear(ffn -> d)(ReLU(Linear(d -> ffn)(LN(x)))).
    const LayerWeights& lw = w.layers[l];
    norm_linear(x, n, lw.ffn_ln_w, lw.ffn_ln_b, ws->xn.data(), lw.ffn1_w, ffn1_pk_[l], lw.ffn1_b,
                a.ffn, h, a.ffn, LinearMode::kSetRelu);
    linear(h, a.ffn, n, a.ffn, lw.ffn2_w, ffn2_pk_[l], lw.ffn2_b, d, x, d, LinearMode::kAdd);
    ws->flops += 4.0 * n * d * a.ffn;
  }
  norm_linear(x, n, w.head_ln_w, w.head_ln_b, ws->xn.data(), w.head_w, head_pk_, w.head_b, a.vocab,
              ws->logits.data(), a.vocab, LinearMode::kSet);
  ws->flops += 2.0 * n * d * a.vocab;
}

}  // namespace aimppi::engine
