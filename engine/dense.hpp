// Dense kernels of the predictor: the products, normalisations, attention
// and token selection that dominate its cost, compiled once per instruction
// set (dense_<isa>.cpp, Eigen for the matrix products) and chosen at run time.
//
// Layout: matrices are row-major float arrays with a leading dimension (ld,
// floats between row starts); weights are PyTorch's Linear layout [out, in].
// Contract of every kernel: no allocation, no threads, no exceptions, no I/O;
// pointers need not be aligned; n >= 0 rows. Results depend only on the
// inputs and the sizes of the call (never on the thread), so a caller that
// partitions work the same way gets bit-identical results.
//
// Accuracy: float32 throughout; sums are reassociated (SIMD), exp is Eigen's
// vectorised one (within a few ulp of std::exp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace aimppi::engine {

enum class LinearMode : int {
  kSet = 0,      // y = x w^T + b
  kSetRelu = 1,  // y = max(0, x w^T + b)
  kAdd = 2,      // y += x w^T + b
};

// Attention of n destination rows over their sources, with the edge
// encodings e_ij folded through the head (exact algebra, cheaper than
// projecting every edge):
//   score_hj = (q_h . k_hj + (Wke_h^T q_h) . e_ij) / sqrt(dh)
//   agg_h    = sum_j a_hj v_hj + Wve_h (sum_j a_hj e_ij),  a_h = softmax_j(score_h)
// where k_j/v_j are the source rows of Wk sn_j + bk and Wv sn_j + bv.
// A row with no source gets agg = 0.
struct AttentionArgs {
  int n = 0;
  int heads = 0, head_dim = 0, edge_hidden = 0;
  int max_sources = 0;
  const float* q = nullptr;  // [n, d], ld_q
  int ld_q = 0;
  const float* keys = nullptr;  // source rows, row index from `sources`, ld_kv
  const float* values = nullptr;
  int ld_kv = 0;
  const std::int32_t* sources = nullptr;  // [n, max_sources]
  const std::int32_t* counts = nullptr;   // [n]
  const float* edges = nullptr;           // [n, max_sources, edge_hidden]
  const float* ke_wt = nullptr;  // [heads, edge_hidden, head_dim]: Wke_h transposed per head
  const float* ve_w = nullptr;   // [d, edge_hidden] (Linear(eh->d).weight)
  // With head_dim = edge_hidden = 16: both per-head products' weights as
  // [heads][16 in][16 out] (transposed once at setup), else null.
  const float* ke_t16 = nullptr;  // [h][k][c] = ke_wt[h][c][k]
  const float* ve_t16 = nullptr;  // [h][k][c] = ve_w[h * 16 + c][k]
  float* agg = nullptr;           // [n, d], ld_agg
  int ld_agg = 0;
  float* qe = nullptr;       // [n, heads * edge_hidden] scratch
  float* ebar = nullptr;     // [n, heads * edge_hidden] scratch
  float* scratch = nullptr;  // attention_scratch_floats(...)
};

// Token choice per row from logits (documented in sampler.hpp): candidates
// are the top_k largest logits (ties: lower index), or every token when
// top_k == 0, top_k >= vocab or greedy; p_i ∝ exp((l_i - l_max) / T) over
// them. Greedy takes the largest logit (lowest index among ties); otherwise
// the first candidate (top-K: decreasing logit; whole vocabulary: increasing
// index) whose cumulative weight exceeds u * Z. A row with forced[i] >= 0
// takes that token. log_lik = (l_k - l_max) / T - log Z, -inf for a forced
// token outside the candidates. Rows with active[i] == 0 are left untouched.
struct SelectArgs {
  int n = 0, vocab = 0, top_k = 0;
  float inv_temperature = 1.0f;
  bool greedy = false;
  const float* logits = nullptr;  // [n, vocab], ld
  int ld = 0;
  const float* uniforms = nullptr;        // [n] in [0, 1)
  const std::uint8_t* active = nullptr;   // [n] or null (all)
  const std::int32_t* forced = nullptr;   // [n] or null; -1: choose
  std::int32_t* tokens = nullptr;         // [n]
  float* log_lik = nullptr;               // [n]
  float* scratch = nullptr;               // select_scratch_floats(...)
  std::int32_t* index_scratch = nullptr;  // select_scratch_ints(top_k)
};

struct DenseKernels {
  const char* isa;  // cpu::name(): the baseline's ("sse2" on x86-64), "avx2", "avx512"

  // y[n, out] (mode) x[n, in] w^T + b, w: [out, in], b: [out] or null.
  void (*linear)(const float* x, int ld_x, int n, int in, const float* w, const float* b, int out,
                 float* y, int ld_y, LinearMode mode);
  // The same product from wp = pack_f32_weights(w): register tiles reading x
  // in place, each output one chain of fused multiply-adds over the inputs in
  // order with the bias added after (so its last bits differ from linear's).
  // Null in the baseline variant: callers then use linear.
  void (*packed_linear)(const float* x, int ld_x, int n, int in, const float* wp, const float* b,
                        int out, float* y, int ld_y, LinearMode mode);
  // y = (x - mean) / sqrt(var + 1e-5) * g + b per row of d (biased variance).
  void (*layer_norm)(const float* x, int ld_x, int n, int d, const float* g, const float* b,
                     float* y, int ld_y);
  void (*attention)(const AttentionArgs& a);
  // z = sigmoid(z) * agg elementwise over [n, d].
  void (*gate)(float* z, int ld_z, const float* agg, int ld_agg, int n, int d);
  // e[m, eh] = max(0, f[m, 6] w^T + b) with w^T given as wt [6, eh].
  void (*edge_encode)(const float* f, int m, const float* wt, const float* b, int eh, float* e);
  // out[i] = (px[i] - x)^2 + (py[i] - y)^2.
  void (*squared_distance)(const float* px, const float* py, int n, float x, float y, float* out);
  // The (at most) cap points nearest to (x, y) with squared distance <= r2,
  // in increasing distance (ties: lower index): indices into best_i, squared
  // distances into best_d; returns their count. dist: scratch of n floats.
  int (*nearest)(const float* px, const float* py, int n, float x, float y, float r2, int cap,
                 float* dist, float* best_d, std::int32_t* best_i);
  void (*select)(const SelectArgs& a);
};

inline int attention_scratch_floats(int heads, int max_sources) {
  return heads * max_sources + 16;
}
inline int select_scratch_floats(int vocab, int top_k) {
  return vocab + 3 * top_k + vocab / 16 + 32;
}
inline int select_scratch_ints(int top_k) {
  return 2 * top_k + 1;
}

// Floats of the packed form of a [out, in] weight matrix for packed_linear:
// blocks of 16 output rows, each [in][16] (zero padded past out).
inline std::size_t f32_packed_elements(int out, int in) {
  return static_cast<std::size_t>((out + 15) / 16) * static_cast<std::size_t>(in) * 16;
}
// Copies w [out, in] into that layout.
void pack_f32_weights(const float* w, int out, int in, float* wp);

// Reduced precision (optional, issue 7): the linear product with bf16
// operands and float32 accumulation (AVX512_BF16's vdpbf16ps). Weights are
// converted once (pack_bf16_weights) into the layout the instruction needs;
// activations are rounded to bf16 (round to nearest even) on the fly per
// call; bias, ReLU and the kAdd sum are applied in float32 as in `linear`.
// Same contract as DenseKernels (no allocation: the converted rows live on
// the stack). Accuracy: each operand carries an 8-bit significand (unit
// roundoff u = 2^-8), so every product x_i w_i is off by at most
// (2u + u^2) |x_i w_i| and a dot product of length k by at most
// (2u + u^2) sum |x_i w_i|; with rounding errors of random sign the typical
// error is ~u sqrt(2/3) (sum (x_i w_i)^2)^(1/2), i.e. it grows like
// 2^-8 sqrt(k) of a typical term (float32: ~2^-24 sqrt(k)).
struct Bf16LinearKernel {
  const char* isa;  // "avx512bf16"
  // y[n, out] (mode) x[n, in] w^T + b with wp = pack_bf16_weights(w [out, in]).
  void (*linear)(const float* x, int ld_x, int n, int in, const std::uint16_t* wp, const float* b,
                 int out, float* y, int ld_y, LinearMode mode);
  // The same product of the rows' layer norm (DenseKernels::layer_norm with
  // gain g and bias beta, [in] each) instead of x: each row is normalised as
  // it is rounded to bf16 and never stored in float32. At in = 64 (the
  // shipped width) the normalised values are the AVX-512 layer norm's bit for
  // bit, so the result is that of layer_norm then linear exactly; at other
  // widths the row's sums are taken in another order (within float32
  // rounding of the two-step result before the bf16 rounding).
  void (*norm_linear)(const float* x, int ld_x, int n, int in, const float* g, const float* beta,
                      const std::uint16_t* wp, const float* b, int out, float* y, int ld_y,
                      LinearMode mode);
};

// bf16 elements of the packed form of a [out, in] weight matrix: blocks of
// 16 output rows, each [ceil(in / 2)][16][2] (pairs of consecutive inputs
// interleaved per output row, zero padded in both directions).
inline std::size_t bf16_packed_elements(int out, int in) {
  return static_cast<std::size_t>((out + 15) / 16) * static_cast<std::size_t>((in + 1) / 2) * 32;
}
// Rounds w (finite floats) to bf16, nearest even, into that layout.
void pack_bf16_weights(const float* w, int out, int in, std::uint16_t* wp);
// float -> bf16 bits, round to nearest even (NaN stays a quiet NaN).
std::uint16_t float_to_bf16(float f);
// The bf16 kernel when compiled in and the CPU (and OS) support AVX512_BF16,
// else nullptr: callers then keep the float32 `linear`.
const Bf16LinearKernel* find_bf16_linear();

// The best variant this CPU supports (chosen once).
const DenseKernels& best_dense_kernels();
// A variant by name, or nullptr when not compiled in or not supported here.
const DenseKernels* find_dense_kernels(std::string_view isa);
// Every variant usable here, baseline first.
std::vector<const DenseKernels*> usable_dense_kernels();

namespace detail {
const DenseKernels& dense_kernels_baseline();
const DenseKernels& dense_kernels_avx2();
const DenseKernels& dense_kernels_avx512();
const Bf16LinearKernel& bf16_linear_avx512();
}  // namespace detail

}  // namespace aimppi::engine
