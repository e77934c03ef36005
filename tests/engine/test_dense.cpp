// Every compiled dense-kernel variant against plain-loop references on
// seeded random inputs, including edge sizes and the chunked products.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>
#include <vector>

#include "engine/dense.hpp"
#include "kernels/cpu_features.hpp"

namespace aimppi::engine {
namespace {

std::vector<float> rnd(std::size_t n, std::mt19937& g, float s = 1.0f) {
  std::uniform_real_distribution<float> u(-s, s);
  std::vector<float> v(n);
  for (float& x : v) x = u(g);
  return v;
}

class Dense : public ::testing::TestWithParam<const DenseKernels*> {};

TEST_P(Dense, Linear) {
  const DenseKernels& k = *GetParam();
  std::mt19937 g(1);
  const int shapes[][3] = {{0, 4, 4},      {1, 1, 1},      {1, 64, 512}, {17, 3, 64},
                           {144, 64, 256}, {400, 128, 64}, {31, 500, 7}};
  for (const auto& s : shapes) {
    const int n = s[0], in = s[1], out = s[2], ldx = in + 3, ldy = out + 5;
    const auto x = rnd(static_cast<std::size_t>(std::max(n, 1)) * ldx, g);
    const auto w = rnd(static_cast<std::size_t>(out) * in, g, 0.3f);
    const auto b = rnd(out, g);
    for (LinearMode mode : {LinearMode::kSet, LinearMode::kSetRelu, LinearMode::kAdd}) {
      auto y = rnd(static_cast<std::size_t>(std::max(n, 1)) * ldy, g);
      const auto y0 = y;
      k.linear(x.data(), ldx, n, in, w.data(), b.data(), out, y.data(), ldy, mode);
      for (int i = 0; i < n; ++i) {
        for (int o = 0; o < out; ++o) {
          double r = b[o];
          for (int c = 0; c < in; ++c) r += static_cast<double>(x[i * ldx + c]) * w[o * in + c];
          if (mode == LinearMode::kAdd) r += y0[i * ldy + o];
          if (mode == LinearMode::kSetRelu) r = std::max(0.0, r);
          ASSERT_NEAR(y[i * ldy + o], r, 1e-4 * (1.0 + std::sqrt(in)))
              << n << "x" << in << "x" << out;
        }
        for (int o = out; o < ldy; ++o)
          ASSERT_EQ(y[i * ldy + o], y0[i * ldy + o]);  // padding untouched
      }
    }
  }
}

// The packed float32 product (AVX2 and AVX-512 variants) against a double
// sum, and against `linear` of the same variant within float32 rounding:
// the model's shapes, rows around the tile of six, `out` not a multiple of
// 16 (part blocks), every mode, with and without bias, padded strides.
TEST_P(Dense, PackedLinear) {
  const DenseKernels& k = *GetParam();
  if (k.packed_linear == nullptr) GTEST_SKIP() << k.isa << " has no packed product";
  std::mt19937 g(13);
  const int shapes[][3] = {{144, 64, 256}, {144, 128, 64}, {1152, 64, 512}, {0, 4, 4},   {1, 1, 1},
                           {7, 33, 100},   {13, 64, 17},   {5, 3, 64},      {31, 500, 7}};
  for (const auto& sh : shapes) {
    const int n = sh[0], in = sh[1], out = sh[2], ldx = in + 3, ldy = out + 5;
    const auto x = rnd(static_cast<std::size_t>(std::max(n, 1)) * ldx, g);
    const auto w = rnd(static_cast<std::size_t>(out) * in, g, 0.3f);
    const auto b = rnd(out, g);
    std::vector<float> wp(f32_packed_elements(out, in));
    pack_f32_weights(w.data(), out, in, wp.data());
    for (LinearMode mode : {LinearMode::kSet, LinearMode::kSetRelu, LinearMode::kAdd}) {
      for (const float* bias : {b.data(), static_cast<const float*>(nullptr)}) {
        const auto y0 = rnd(static_cast<std::size_t>(std::max(n, 1)) * ldy, g);
        auto y = y0, yl = y0;
        k.packed_linear(x.data(), ldx, n, in, wp.data(), bias, out, y.data(), ldy, mode);
        k.linear(x.data(), ldx, n, in, w.data(), bias, out, yl.data(), ldy, mode);
        for (int i = 0; i < n; ++i) {
          for (int o = 0; o < out; ++o) {
            double r = bias != nullptr ? bias[o] : 0.0, abs_sum = 0.0;
            for (int c = 0; c < in; ++c) {
              r += static_cast<double>(x[i * ldx + c]) * w[o * in + c];
              abs_sum += std::abs(static_cast<double>(x[i * ldx + c]) * w[o * in + c]);
            }
            if (mode == LinearMode::kAdd) r += y0[i * ldy + o];
            if (mode == LinearMode::kSetRelu) r = std::max(0.0, r);
            const double tol = 1e-6 * (abs_sum + std::abs(r) + 1.0);
            ASSERT_NEAR(y[i * ldy + o], r, tol) << n << "x" << in << "x" << out;
            ASSERT_NEAR(y[i * ldy + o], yl[i * ldy + o], 2 * tol) << n << "x" << in << "x" << out;
          }
          for (int o = out; o < ldy; ++o) ASSERT_EQ(y[i * ldy + o], y0[i * ldy + o]);
        }
        for (std::size_t r = static_cast<std::size_t>(n) * ldy; r < y.size(); ++r) {
          ASSERT_EQ(y[r], y0[r]);  // rows beyond n untouched
        }
      }
    }
  }
}

TEST_P(Dense, LayerNormAndGate) {
  const DenseKernels& k = *GetParam();
  std::mt19937 g(2);
  for (int d : {1, 7, 16, 64, 100}) {
    const int n = 5;
    const auto x = rnd(n * d, g, 3.0f), gm = rnd(d, g), bt = rnd(d, g);
    std::vector<float> y(n * d);
    k.layer_norm(x.data(), d, n, d, gm.data(), bt.data(), y.data(), d);
    for (int i = 0; i < n; ++i) {
      double m = 0, v = 0;
      for (int c = 0; c < d; ++c) m += x[i * d + c];
      m /= d;
      for (int c = 0; c < d; ++c) v += (x[i * d + c] - m) * (x[i * d + c] - m);
      v /= d;
      for (int c = 0; c < d; ++c) {
        ASSERT_NEAR(y[i * d + c], (x[i * d + c] - m) / std::sqrt(v + 1e-5) * gm[c] + bt[c], 1e-4);
      }
    }
    auto z = rnd(n * d, g, 30.0f);
    const auto z0 = z, a = rnd(n * d, g);
    k.gate(z.data(), d, a.data(), d, n, d);
    for (int i = 0; i < n * d; ++i) ASSERT_NEAR(z[i], a[i] / (1.0 + std::exp(-z0[i])), 1e-6);
  }
}

// Attention with per-edge key/value projection, as the spec writes it.
TEST_P(Dense, AttentionMatchesDirectFormula) {
  const DenseKernels& k = *GetParam();
  std::mt19937 g(3);
  for (auto [H, dh, eh] :
       {std::tuple{4, 16, 16}, std::tuple{2, 16, 16}, std::tuple{2, 8, 5}, std::tuple{1, 3, 16}}) {
    // The four-head case with up to 19 sources: 76 scores, whole packets of
    // 16 and a part one in the softmax of the AVX-512 row.
    const int d = H * dh, n = 23, S = 40, maxs = H == 4 ? 19 : 7, ld_kv = d + 2;
    const auto q = rnd(n * d, g), keys = rnd(S * ld_kv, g), vals = rnd(S * ld_kv, g);
    const auto e = rnd(n * maxs * eh, g), wke = rnd(d * eh, g, 0.5f), wve = rnd(d * eh, g, 0.5f);
    std::vector<std::int32_t> src(n * maxs), cnt(n);
    std::uniform_int_distribution<int> us(0, S - 1), uc(0, maxs);
    for (int i = 0; i < n; ++i) {
      cnt[i] = i == 0 ? 0 : uc(g);
      for (int j = 0; j < maxs; ++j) src[i * maxs + j] = us(g);
    }
    std::vector<float> ke_wt(H * eh * dh);
    for (int r = 0; r < d; ++r) {
      for (int c = 0; c < eh; ++c) ke_wt[((r / dh) * eh + c) * dh + r % dh] = wke[r * eh + c];
    }
    // The 16-wide heads also with the weights transposed at setup (the
    // register products of the SIMD kernels), as the predictor passes them.
    std::vector<float> ke_t16(H * 256), ve_t16(H * 256);
    if (dh == 16 && eh == 16) {
      for (int h = 0; h < H; ++h)
        for (int kk = 0; kk < 16; ++kk)
          for (int c = 0; c < 16; ++c) {
            ke_t16[h * 256 + kk * 16 + c] = ke_wt[h * 256 + c * 16 + kk];
            ve_t16[h * 256 + kk * 16 + c] = wve[(h * 16 + c) * 16 + kk];
          }
    }
    for (const bool t16 : {false, true}) {
      if (t16 && !(dh == 16 && eh == 16)) continue;
      SCOPED_TRACE(t16 ? "transposed 16-wide head weights" : "general head weights");
      std::vector<float> agg(n * d, 99.0f), qe(n * H * eh), eb(n * H * eh),
          scratch(attention_scratch_floats(H, maxs));
      AttentionArgs a;
      a.n = n;
      a.heads = H;
      a.head_dim = dh;
      a.edge_hidden = eh;
      a.max_sources = maxs;
      a.q = q.data();
      a.ld_q = d;
      a.keys = keys.data();
      a.values = vals.data();
      a.ld_kv = ld_kv;
      a.sources = src.data();
      a.counts = cnt.data();
      a.edges = e.data();
      a.ke_wt = ke_wt.data();
      a.ve_w = wve.data();
      a.ke_t16 = t16 ? ke_t16.data() : nullptr;
      a.ve_t16 = t16 ? ve_t16.data() : nullptr;
      a.agg = agg.data();
      a.ld_agg = d;
      a.qe = qe.data();
      a.ebar = eb.data();
      a.scratch = scratch.data();
      k.attention(a);
      for (int i = 0; i < n; ++i) {
        std::vector<double> ref(d, 0.0);
        for (int h = 0; h < H; ++h) {
          std::vector<double> s(cnt[i]);
          std::vector<std::vector<double>> v(cnt[i], std::vector<double>(dh));
          for (int j = 0; j < cnt[i]; ++j) {
            const int sj = src[i * maxs + j];
            const float* ej = &e[(i * maxs + j) * eh];
            double dotp = 0;
            for (int r = h * dh; r < (h + 1) * dh; ++r) {
              double kr = keys[sj * ld_kv + r], vr = vals[sj * ld_kv + r];
              for (int c = 0; c < eh; ++c)
                kr += wke[r * eh + c] * ej[c], vr += wve[r * eh + c] * ej[c];
              dotp += q[i * d + r] * kr;
              v[j][r - h * dh] = vr;
            }
            s[j] = dotp / std::sqrt(static_cast<double>(dh));
          }
          if (cnt[i] == 0) continue;
          const double mx = *std::max_element(s.begin(), s.end());
          double z = 0;
          for (double& x : s) z += (x = std::exp(x - mx));
          for (int j = 0; j < cnt[i]; ++j) {
            for (int r = 0; r < dh; ++r) ref[h * dh + r] += s[j] / z * v[j][r];
          }
        }
        for (int r = 0; r < d; ++r) ASSERT_NEAR(agg[i * d + r], ref[r], 2e-5) << "row " << i;
      }
    }
  }
}

TEST_P(Dense, SelectTopKGreedyForced) {
  const DenseKernels& k = *GetParam();
  std::mt19937 g(4);
  // quant: logits rounded to integers, so that ties cross the top-K
  // boundary (about 32 logits share the largest value at V = 512), and
  // row 5 all equal (every logit ties).
  for (bool quant : {false, true})
    for (int V : {1, 5, 16, 33, 130, 512}) {
      for (int top : {0, 1, 3, 8, 16, 40}) {
        const int n = 9;
        auto l = rnd(n * V, g, 4.0f);
        l[3 * V + V / 2] = l[3 * V];  // a tie
        if (quant) {
          for (float& x : l) x = std::round(x);
          for (int v = 0; v < V; ++v) l[5 * V + v] = 1.5f;
        }
        const auto u = rnd(n, g, 0.5f);
        std::vector<float> uni(n);
        for (int i = 0; i < n; ++i) uni[i] = u[i] + 0.5f;
        for (bool greedy : {false, true}) {
          std::vector<std::int32_t> tok(n, -7), idx(select_scratch_ints(top)), forced(n, -1);
          std::vector<float> ll(n), scratch(select_scratch_floats(V, top));
          std::vector<std::uint8_t> active(n, 1);
          active[2] = 0;
          forced[4] = V - 1;
          SelectArgs a;
          a.n = n;
          a.vocab = V;
          a.top_k = top;
          a.inv_temperature = 1.0f / 0.7f;
          a.greedy = greedy;
          a.logits = l.data();
          a.ld = V;
          a.uniforms = uni.data();
          a.active = active.data();
          a.forced = forced.data();
          a.tokens = tok.data();
          a.log_lik = ll.data();
          a.scratch = scratch.data();
          a.index_scratch = idx.data();
          k.select(a);
          EXPECT_EQ(tok[2], -7);
          for (int i = 0; i < n; ++i) {
            if (i == 2) continue;
            const float* li = &l[i * V];
            std::vector<int> order(V);
            std::iota(order.begin(), order.end(), 0);
            std::stable_sort(order.begin(), order.end(),
                             [&](int p, int q) { return li[p] > li[q]; });
            const bool full = greedy || top == 0 || top >= V;
            const int K = full ? V : top;
            std::vector<int> cand(order.begin(), order.begin() + K);
            if (full) std::sort(cand.begin(), cand.end());  // increasing index
            double z = 0;
            for (int c : cand) z += std::exp((li[c] - li[order[0]]) / 0.7);
            int expect = order[0];
            if (i == 4) {
              expect = V - 1;
            } else if (!greedy) {
              double acc = 0;
              expect = cand.back();
              for (int c : cand) {
                acc += std::exp((li[c] - li[order[0]]) / 0.7);
                if (uni[i] * z < acc) {
                  expect = c;
                  break;
                }
              }
            }
            EXPECT_EQ(tok[i], expect) << "V " << V << " top " << top << " row " << i;
            const bool inside = std::find(cand.begin(), cand.end(), tok[i]) != cand.end();
            if (inside) {
              EXPECT_NEAR(ll[i], (li[tok[i]] - li[order[0]]) / 0.7 - std::log(z), 1e-4);
            } else {
              EXPECT_TRUE(std::isinf(ll[i]) && ll[i] < 0);
            }
          }
        }
      }
    }
}

TEST_P(Dense, EdgeEncodeAndDistance) {
  const DenseKernels& k = *GetParam();
  std::mt19937 g(5);
  for (int eh : {1, 16, 21}) {
    const int m = 11;
    const auto f = rnd(m * 6, g), wt = rnd(6 * eh, g), b = rnd(eh, g);
    std::vector<float> e(m * eh);
    k.edge_encode(f.data(), m, wt.data(), b.data(), eh, e.data());
    for (int j = 0; j < m; ++j) {
      for (int c = 0; c < eh; ++c) {
        double r = b[c];
        for (int q = 0; q < 6; ++q) r += f[j * 6 + q] * wt[q * eh + c];
        ASSERT_NEAR(e[j * eh + c], std::max(0.0, r), 1e-5);
      }
    }
  }
  const auto px = rnd(37, g, 50.0f), py = rnd(37, g, 50.0f);
  std::vector<float> out(37);
  k.squared_distance(px.data(), py.data(), 37, 1.5f, -2.0f, out.data());
  for (int i = 0; i < 37; ++i) {
    ASSERT_NEAR(out[i], (px[i] - 1.5f) * (px[i] - 1.5f) + (py[i] + 2.0f) * (py[i] + 2.0f), 1e-2);
  }
}

TEST_P(Dense, Nearest) {
  const DenseKernels& k = *GetParam();
  std::mt19937 g(6);
  // Radii: some, all and few points inside; quant: integer positions (many
  // ties, which push the candidates of the ranked selection over its cap:
  // the fallback).
  for (bool quant : {false, true})
    for (float r2 : {400.0f, 1e9f, 9.0f})
      for (int n : {0, 1, 15, 16, 17, 200, 1000}) {
        for (int cap : {1, 3, 8, 16}) {
          auto px = rnd(std::max(n, 1), g, 30.0f), py = rnd(std::max(n, 1), g, 30.0f);
          if (quant) {
            for (float& v : px) v = std::round(v * 0.2f);
            for (float& v : py) v = std::round(v * 0.2f);
          }
          if (n > 5) px[5] = px[2], py[5] = py[2];  // a tie
          std::vector<float> dist(std::max(n, 1)), bd(cap);
          std::vector<std::int32_t> bi(cap);
          const int cnt = k.nearest(px.data(), py.data(), n, 1.0f, 2.0f, r2, cap, dist.data(),
                                    bd.data(), bi.data());
          std::vector<std::pair<float, int>> ref;
          for (int i = 0; i < n; ++i) {
            const float d = (px[i] - 1.0f) * (px[i] - 1.0f) + (py[i] - 2.0f) * (py[i] - 2.0f);
            if (d <= r2) ref.push_back({d, i});
          }
          std::stable_sort(ref.begin(), ref.end(),
                           [](auto& a, auto& b) { return a.first < b.first; });
          ASSERT_EQ(cnt, std::min<int>(cap, ref.size())) << n << " " << cap << " " << r2;
          for (int c = 0; c < cnt; ++c) {
            EXPECT_EQ(bi[c], ref[c].second) << n << " " << cap << " " << r2 << " " << quant;
            EXPECT_FLOAT_EQ(bd[c], ref[c].first);
          }
        }
      }
}

INSTANTIATE_TEST_SUITE_P(Isa, Dense, ::testing::ValuesIn(usable_dense_kernels()),
                         [](const ::testing::TestParamInfo<const DenseKernels*>& p) {
                           return std::string(p.param->isa);
                         });

TEST(DenseDispatch, FindsVariants) {
  EXPECT_NE(find_dense_kernels(cpu::name(cpu::baseline())), nullptr);
  EXPECT_EQ(find_dense_kernels("nonsense"), nullptr);
  EXPECT_EQ(usable_dense_kernels().front()->isa, cpu::name(cpu::baseline()));
  EXPECT_EQ(&best_dense_kernels(), usable_dense_kernels().back());
}

// bf16 (issue 7). Rounding: bf16 keeps an 8-bit significand, unit roundoff
// u = 2^-8, so each product x_i w_i is off by at most (2u + u^2) |x_i w_i|.
TEST(DenseBf16, RoundsToNearestEven) {
  EXPECT_EQ(float_to_bf16(1.0f), 0x3f80);
  EXPECT_EQ(float_to_bf16(-2.0f), 0xc000);
  EXPECT_EQ(float_to_bf16(1.0f + 0x1p-8f), 0x3f80);      // tie, down to even
  EXPECT_EQ(float_to_bf16(1.0f + 3 * 0x1p-8f), 0x3f82);  // tie, up to even
  EXPECT_EQ(float_to_bf16(1.0f + 0x1p-8f + 0x1p-20f), 0x3f81);
  EXPECT_EQ(float_to_bf16(0.0f), 0);
  const std::uint16_t nan = float_to_bf16(std::nanf(""));
  EXPECT_EQ(nan & 0x7f80, 0x7f80);
  EXPECT_NE(nan & 0x7f, 0);
}

float bf16_value(float f) {
  const std::uint32_t u = static_cast<std::uint32_t>(float_to_bf16(f)) << 16;
  float r;
  std::memcpy(&r, &u, sizeof(r));
  return r;
}

// The bf16 kernel against (1) the float32 kernel, within the worst-case
// bound (2u + u^2) sum |x_i w_i| (+ the float32 kernel's own tolerance), and
// (2) a double sum of the bf16-rounded operands, within float32 summation
// error (1e-5 of sum |x~_i w~_i|): that checks the packing and the rounding
// exactly. Also the typical error: the RMS of err / (sum (x_i w_i)^2)^(1/2)
// stays below 2u (random rounding errors give ~u sqrt(2/3) ~ 0.8 u), i.e. the
// error grows like 2^-8 sqrt(k).
TEST(DenseBf16, LinearAgainstFloat32) {
  const Bf16LinearKernel* bk = find_bf16_linear();
  if (bk == nullptr) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  const DenseKernels& fk = best_dense_kernels();
  std::mt19937 g(11);
  constexpr double u = 0x1p-8;
  // The model's shapes (144 rows = 16 rollouts x 9 agents; d 64, ffn 128,
  // projections 256 / 128, vocabulary 512, 197 map segments) and edge cases:
  // n = 0, 1, rows not a multiple of the tile (6), odd and tiny `in`, `out`
  // not a multiple of 16, inputs longer than one chunk (2048).
  const int shapes[][3] = {{144, 64, 256}, {144, 64, 128}, {144, 64, 64},  {144, 128, 64},
                           {144, 64, 512}, {197, 64, 64},  {0, 4, 4},      {1, 1, 1},
                           {1, 64, 512},   {17, 3, 64},    {7, 33, 100},   {31, 500, 7},
                           {5, 65, 17},    {3, 2500, 20},  {13, 4097, 33}, {2, 0, 5}};
  double sq = 0.0;
  long count = 0;
  for (const auto& s : shapes) {
    const int n = s[0], in = s[1], out = s[2], ldx = in + 3, ldy = out + 5;
    const auto x = rnd(static_cast<std::size_t>(std::max(n, 1)) * ldx, g);
    const auto w = rnd(static_cast<std::size_t>(out) * std::max(in, 1), g, 0.3f);
    const auto b = rnd(out, g);
    std::vector<std::uint16_t> wp(bf16_packed_elements(out, in));
    pack_bf16_weights(w.data(), out, in, wp.data());
    for (LinearMode mode : {LinearMode::kSet, LinearMode::kSetRelu, LinearMode::kAdd}) {
      for (const float* bias : {b.data(), static_cast<const float*>(nullptr)}) {
        auto y = rnd(static_cast<std::size_t>(std::max(n, 1)) * ldy, g);
        const auto y0 = y;
        auto yf = y;
        bk->linear(x.data(), ldx, n, in, wp.data(), bias, out, y.data(), ldy, mode);
        fk.linear(x.data(), ldx, n, in, w.data(), bias, out, yf.data(), ldy, mode);
        for (int i = 0; i < n; ++i) {
          for (int o = 0; o < out; ++o) {
            double abs_sum = 0.0, sq_sum = 0.0, rounded = bias ? bias[o] : 0.0, rabs = 0.0;
            for (int c = 0; c < in; ++c) {
              const double xv = x[i * ldx + c], wv = w[o * in + c];
              abs_sum += std::abs(xv * wv);
              sq_sum += xv * wv * xv * wv;
              const double p =
                  static_cast<double>(bf16_value(x[i * ldx + c])) * bf16_value(w[o * in + c]);
              rounded += p;
              rabs += std::abs(p);
            }
            if (mode == LinearMode::kAdd) rounded += y0[i * ldy + o];
            if (mode == LinearMode::kSetRelu) rounded = std::max(0.0, rounded);
            const double got = y[i * ldy + o], f32 = yf[i * ldy + o];
            ASSERT_LE(std::abs(got - f32), (2 * u + u * u) * abs_sum + 1e-4 * (1.0 + std::sqrt(in)))
                << n << "x" << in << "x" << out << " row " << i << " col " << o;
            ASSERT_NEAR(got, rounded, 1e-5 * (1.0 + rabs + std::abs(rounded)))
                << n << "x" << in << "x" << out << " row " << i << " col " << o;
            if (mode == LinearMode::kSet && sq_sum > 0.0) {
              sq += (got - f32) * (got - f32) / sq_sum;
              ++count;
            }
          }
          for (int o = out; o < ldy; ++o) ASSERT_EQ(y[i * ldy + o], y0[i * ldy + o]);
        }
        for (std::size_t r = static_cast<std::size_t>(n) * ldy; r < y.size(); ++r) {
          ASSERT_EQ(y[r], y0[r]);  // rows beyond n untouched (n = 0)
        }
      }
    }
  }
  const double rms = std::sqrt(sq / std::max<long>(count, 1));
  std::printf("[ bf16 ] %ld outputs: RMS of error / (sum (x w)^2)^(1/2) = %.3e = %.2f u\n", count,
              rms, rms / u);
  EXPECT_LT(rms, 2 * u);
}

// The product of the rows' layer norm against the two steps it fuses (the
// AVX-512 layer norm into a float32 buffer, then the bf16 product): bit for
// bit at the shipped width 64, for every mode, with and without bias, row
// counts around the tile of six, padded leading dimensions, rows of very
// different scales; at other widths (one chunk and several) within the bf16
// rounding of the normalised inputs, whose float32 values may differ in the
// last bit (2^-8 relative of sum |xn_i w_i|, + float32 summation).
TEST(DenseBf16, NormLinearIsLayerNormThenLinear) {
  const Bf16LinearKernel* bk = find_bf16_linear();
  const DenseKernels* fk = find_dense_kernels("avx512");
  if (bk == nullptr || fk == nullptr) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  std::mt19937 g(12);
  constexpr double u = 0x1p-8;
  const int shapes[][3] = {{144, 64, 256}, {144, 64, 128}, {1152, 64, 512},
                           {1, 64, 16},    {7, 64, 100},   {0, 64, 64},
                           {13, 48, 70},   {5, 3, 20},     {3, 2500, 33}};
  for (const auto& s : shapes) {
    const int n = s[0], in = s[1], out = s[2], ldx = in + 5, ldy = out + 3;
    auto x = rnd(static_cast<std::size_t>(std::max(n, 1)) * ldx, g, 3.0f);
    for (int i = 0; i < n; i += 4) {  // some rows far from zero mean and unit scale
      for (int c = 0; c < in; ++c) x[i * ldx + c] = 40.0f + 1e-3f * x[i * ldx + c];
    }
    const auto gain = rnd(in, g, 2.0f), beta = rnd(in, g);
    const auto w = rnd(static_cast<std::size_t>(out) * in, g, 0.3f);
    const auto b = rnd(out, g);
    std::vector<std::uint16_t> wp(bf16_packed_elements(out, in));
    pack_bf16_weights(w.data(), out, in, wp.data());
    std::vector<float> xn(static_cast<std::size_t>(std::max(n, 1)) * in);
    fk->layer_norm(x.data(), ldx, n, in, gain.data(), beta.data(), xn.data(), in);
    for (LinearMode mode : {LinearMode::kSet, LinearMode::kSetRelu, LinearMode::kAdd}) {
      for (const float* bias : {b.data(), static_cast<const float*>(nullptr)}) {
        const auto y0 = rnd(static_cast<std::size_t>(std::max(n, 1)) * ldy, g);
        auto fused = y0, steps = y0;
        bk->norm_linear(x.data(), ldx, n, in, gain.data(), beta.data(), wp.data(), bias, out,
                        fused.data(), ldy, mode);
        bk->linear(xn.data(), in, n, in, wp.data(), bias, out, steps.data(), ldy, mode);
        for (int i = 0; i < n; ++i) {
          for (int o = 0; o < ldy; ++o) {
            const float got = fused[i * ldy + o], want = steps[i * ldy + o];
            if (in == 64 || o >= out) {
              ASSERT_EQ(got, want) << n << "x" << in << "x" << out << " row " << i << " col " << o;
              continue;
            }
            double abs_sum = 0.0;
            for (int c = 0; c < in; ++c) abs_sum += std::abs(xn[i * in + c] * w[o * in + c]);
            ASSERT_NEAR(got, want, 2 * u * abs_sum + 1e-5 * (1.0 + std::abs(want)))
                << n << "x" << in << "x" << out << " row " << i << " col " << o;
          }
        }
        for (std::size_t r = static_cast<std::size_t>(n) * ldy; r < fused.size(); ++r) {
          ASSERT_EQ(fused[r], y0[r]);  // rows beyond n untouched
        }
      }
    }
  }
}

}  // namespace
}  // namespace aimppi::engine
