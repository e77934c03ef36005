// The predictor network (docs/model_spec.md §4-§7) evaluated one token step
// at a time over a batch of rows, with per-layer temporal key/value caches
// and map keys/values computed once per call.
//
// Rows: a Workspace holds n = rollouts x agents rows, row = rollout * agents
// + agent (the ego is agent 0 of every rollout). Agent attention links rows
// of the same rollout only. Every dense product runs over all rows at once
// (DenseKernels, Eigen); neighbour selection and edge features are per row.
//
// Units: metres, radians. Poses are reconstructed token-boundary poses.
//
// Thread-safety: a Predictor and a MapCache are read-only during forward();
// distinct Workspaces may run forward() concurrently. Nothing allocates after
// Workspace::allocate / MapCache::allocate.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "aimppi/status.hpp"
#include "engine/dense.hpp"
#include "engine/map_tokens.hpp"
#include "engine/model_weights.hpp"
#include "engine/tokens.hpp"
#include "kernels/aligned.hpp"

namespace aimppi::engine {

template <typename T>
using Buffer = aimppi::detail::AlignedVector<T>;

// Map segments of one call: geometry and, per layer, the map block's keys
// Wk LN_src(m) + bk and values Wv LN_src(m) + bv, each [segments, d].
struct MapCache {
  void allocate(const ModelArch& arch, int max_segments);
  int segments = 0;
  int capacity = 0;
  Buffer<float> x, y, cos_h, sin_h, mid_x, mid_y;  // [segments]
  Buffer<float> features;                          // [segments, 4]
  Buffer<float> m, mn, tmp;                        // [segments, d]: features, normalised, hidden
  Buffer<float> keys, values;                      // [layers, capacity, d]
};

struct Workspace {
  void allocate(const ModelArch& arch, int max_rows, int max_segments);
  int capacity = 0;  // rows
  int n = 0;         // rows in use
  int agents = 0;    // rows per rollout (n % agents == 0)

  // State of each row at the current step: pose (and its cos/sin), the
  // displacement from the previous boundary, token, validity, ego flag.
  Buffer<float> px, py, ph, pc, ps, dx, dy;
  Buffer<std::int32_t> token;
  Buffer<std::uint8_t> valid, ego;

  // The last `window` steps: slot = step % window; ring_step[slot] is the
  // step held there (-1: none). Per slot: poses and validity of every row,
  // and per layer the temporal keys/values [layers][window][capacity, d].
  Buffer<std::int32_t> ring_step;
  Buffer<float> rpx, rpy, rpc, rps, rph;  // [window, capacity]
  Buffer<std::uint8_t> rvalid;            // [window, capacity]
  Buffer<float> ring_k, ring_v;

  // Activations.
  Buffer<float> motion;         // [capacity, 3]
  Buffer<float> x, xn, agg, z;  // [capacity, d]
  Buffer<float> hidden;         // [capacity, max(d, ffn)]
  Buffer<float> proj;           // [capacity, 4d]: q | k | v | gate part of xn (+ bias)
  Buffer<float> logits;         // [capacity, vocab]
  Buffer<float> qe, ebar;       // [capacity, heads * edge_hidden]: attention scratch

  // Edges of the three blocks: sources, counts, features, encodings.
  struct Edges {
    int max_sources = 0;
    Buffer<std::int32_t> sources, counts;
    Buffer<float> features;  // [capacity, max_sources, 6]
    Buffer<float> encoded;   // [capacity, max_sources, edge_hidden]
  } temporal, map, agent;

  Buffer<float> dist;      // [max_segments]
  Buffer<float> scratch;   // attention scratch
  Buffer<float> sel_dist;  // [max(map, agent) neighbours]
  double flops = 0.0;      // counted by forward()
};

class Predictor {
 public:
  // Packs the weights for the dense kernels; isa "" picks the best variant.
  // bf16: the products of the network whose input is at least 16 wide run
  // with bf16 operands (Bf16LinearKernel) when this CPU has AVX512_BF16 and
  // the dense kernels are the AVX-512 ones; otherwise (or with bf16 false)
  // everything stays float32, no error: those products then run from
  // float32 weights packed here (DenseKernels::packed_linear) on the AVX2 and
  // AVX-512 variants, from the row-major weights (`linear`) on the baseline.
  Status init(const Model& model, std::string_view isa, bool bf16 = false);

  const ModelArch& arch() const { return model_->arch(); }
  const Vocabulary& vocab() const { return vocab_; }
  const DenseKernels& kernels() const { return *k_; }
  // The bf16 kernel in use, or nullptr (float32 throughout).
  const Bf16LinearKernel* bf16_kernel() const { return bf_; }

  // Map features and per-layer keys/values of `count` segments. Returns the
  // counted FLOPs.
  double encode_map(const MapSegment* seg, int count, MapCache* cache) const;

  // One step `step` (absolute token-step index) for ws->n rows: pushes the
  // rows' current poses into the ring, selects neighbours, computes edges
  // and writes logits [n, vocab]. Adds the counted FLOPs to ws->flops.
  void forward(int step, const MapCache& map, Workspace* ws) const;

 private:
  // The packed weights of one product: bf16 (pack_bf16_weights) when the
  // bf16 kernel runs, else float32 (pack_f32_weights) when the dense kernels
  // have packed_linear; both empty: `linear` from the row-major weights.
  struct Packed {
    Buffer<std::uint16_t> bf16;
    Buffer<float> f32;
  };
  struct Block {
    Buffer<float> wcat, bcat;                    // [proj, d], [proj]: q (| k | v) | gate-xn part
    Buffer<float> wga;                           // [d, d] gate weights acting on agg
    Packed wcat_pk, wga_pk, out_pk, k_pk, v_pk;  // k_pk, v_pk: map block (encode_map)
    Buffer<float> ke_wt;                         // [heads, eh, dh]: Wke per head, transposed
    Buffer<float> ke_t16, ve_t16;                // AttentionArgs::ke_t16 / ve_t16 (16-wide heads)
    const BlockWeights* w = nullptr;
    int proj = 0;  // 4d (temporal, agent) or 2d (map)
  };
  void attention_block(const Block& b, int layer, int kind, int slot, const MapCache& map,
                       Workspace* ws) const;
  void edges(int step, const MapCache& map, Workspace* ws) const;

  // y (mode) x w^T + b: the bf16 kernel when wp holds bf16 weights, the
  // packed float32 product when it holds those, else `linear`.
  void linear(const float* x, int ld_x, int n, int in, const float* w, const Packed& wp,
              const float* b, int out, float* y, int ld_y, LinearMode mode) const {
    if (bf_ != nullptr && !wp.bf16.empty()) {
      bf_->linear(x, ld_x, n, in, wp.bf16.data(), b, out, y, ld_y, mode);
    } else if (!wp.f32.empty()) {
      k_->packed_linear(x, ld_x, n, in, wp.f32.data(), b, out, y, ld_y, mode);
    } else {
      k_->linear(x, ld_x, n, in, w, b, out, y, ld_y, mode);
    }
  }

  // y (mode) LN(x) w^T + b (gain g, bias beta): fused into the bf16 product
  // when it runs (Bf16LinearKernel::norm_linear; bit for bit the two steps
  // at the shipped width, which is the only width fused), else the layer
  // norm into xn and the product from there.
  void norm_linear(const float* x, int n, const float* g, const float* beta, float* xn,
                   const float* w, const Packed& wp, const float* b, int out, float* y, int ld_y,
                   LinearMode mode) const {
    const int d = arch().d;
    if (bf_ != nullptr && !wp.bf16.empty() && d == 64) {
      bf_->norm_linear(x, d, n, d, g, beta, wp.bf16.data(), b, out, y, ld_y, mode);
    } else {
      k_->layer_norm(x, d, n, d, g, beta, xn, d);
      linear(xn, d, n, d, w, wp, b, out, y, ld_y, mode);
    }
  }

  const Model* model_ = nullptr;
  const DenseKernels* k_ = nullptr;
  const Bf16LinearKernel* bf_ = nullptr;
  std::vector<Packed> ffn1_pk_, ffn2_pk_;  // [layers]
  Packed motion2_pk_, map2_pk_, head_pk_;
  Vocabulary vocab_;
  std::vector<Block> blocks_;  // [layers * 3]: temporal, map, agent
  Buffer<float> edge_wt_;      // [6, eh]
};

}  // namespace aimppi::engine
