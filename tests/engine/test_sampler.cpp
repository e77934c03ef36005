// The batched sampler: agrees with the literal reference implementation,
// follows the ego plan, and is bit-identical whatever the thread count.
#include <Random123/philox.h>
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cstring>
#include <numeric>
#include <string>
#include <thread>

#include "engine/dense.hpp"
#include "engine/reference_model.hpp"
#include "engine/sampler.hpp"
#include "support/engine_scene.hpp"
#include "support/model_writer.hpp"

namespace aimppi::engine {
namespace {

struct Fixture {
  Model model;
  Vocabulary vocab;
  explicit Fixture(const ModelArch& a, std::uint32_t seed = 3) {
    const auto bytes = test::random_model_bytes(a, seed);
    const Status s = Model::from_bytes(bytes.data(), bytes.size(), &model);
    EXPECT_TRUE(s.is_ok()) << s.message();
    EXPECT_TRUE(Vocabulary::create(model.weights().vocab_poses, a.vocab, a.token_box_length,
                                   a.token_box_width, &vocab)
                    .is_ok());
  }
};

SamplerOptions small_options() {
  SamplerOptions o;
  o.groups = 3;
  o.rollouts = 4;
  o.max_agents = 5;
  o.max_map_segments = 256;
  o.history_steps = 3;
  o.future_steps = 4;
  o.top_k = 6;
  o.workers = 2;
  o.record_logits = true;
  return o;
}

// Checks the engine's rollout (g, b) against the reference: logits at every
// step, and for greedy draws the argmax.
void check_against_reference(const Model& model, const test::TestScene& sc, const Sampler& s, int g,
                             int b, bool greedy) {
  const SamplerOutput& out = s.output();
  const SamplerOptions& o = s.options();
  const int A = sc.agents, h = o.history_steps, K = o.future_steps, V = out.vocab;
  test::ReferenceInput in;
  in.agents = A;
  in.steps = h + K - 1;
  in.map = sc.map;
  in.tokens.assign(sc.tokens.begin(), sc.tokens.end());
  in.poses = sc.poses;
  in.valid = sc.valid;
  for (int t = 0; t + 1 < K; ++t) {
    for (int a = 0; a < A; ++a) {
      const bool sim = out.simulated[a] != 0;
      in.tokens.push_back(sim ? out.tokens[out.token_index(g, a, t, b)] : 0);
      const std::size_t pi = out.pose_index(g, a, 5 * t + 4, b);
      in.poses.push_back({out.x[pi], out.y[pi], out.heading[pi]});
      in.valid.push_back(sim ? 1 : 0);
    }
  }
  for (int i = 0; i < static_cast<int>(in.tokens.size()); ++i) {
    if (!in.valid[i]) in.tokens[i] = 0;
  }
  const std::vector<double> ref = test::Reference(model).logits(in);
  double worst = 0.0;
  for (int st = 0; st < K; ++st) {
    const int t = h - 1 + st;
    for (int a = 0; a < A; ++a) {
      if (!out.simulated[a]) continue;
      const float* e = out.logits + ((static_cast<std::size_t>(g) * K + st) * o.rollouts * A +
                                     static_cast<std::size_t>(b) * A + a) *
                                        V;
      const double* r = &ref[(static_cast<std::size_t>(t) * A + a) * V];
      double scale = 0.0;
      for (int k = 0; k < V; ++k) scale = std::max(scale, std::abs(r[k]));
      for (int k = 0; k < V; ++k)
        worst = std::max(worst, std::abs(e[k] - r[k]) / std::max(scale, 1.0));
      if (greedy && !(a == 0 && o.ego == EgoMode::kForced)) {
        const int best = static_cast<int>(std::max_element(r, r + V) - r);
        EXPECT_EQ(out.tokens[out.token_index(g, a, st, b)], best)
            << "g " << g << " a " << a << " s " << st;
      }
    }
  }
  EXPECT_LT(worst, 2e-5) << "group " << g << " rollout " << b;
}

TEST(Sampler, MatchesReferenceSampled) {
  Fixture f(test::small_arch());
  const SamplerOptions o = small_options();
  Sampler s(f.model, o);
  ASSERT_TRUE(s.setup_status().is_ok()) << s.setup_status().message();
  const test::TestScene sc =
      test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 11, 3);
  ASSERT_TRUE(s.prepare(sc.input(42)).is_ok());
  ASSERT_TRUE(s.run_serial().is_ok());
  for (int g = 0; g < o.groups; ++g) {
    for (int b = 0; b < o.rollouts; ++b) check_against_reference(f.model, sc, s, g, b, false);
  }
  // Rollouts differ (sampling), the late agent is simulated.
  const SamplerOutput& out = s.output();
  EXPECT_TRUE(out.simulated[3]);
  int differ = 0;
  for (int a = 1; a < 5; ++a) {
    for (int st = 0; st < o.future_steps; ++st) {
      differ +=
          out.tokens[out.token_index(0, a, st, 0)] != out.tokens[out.token_index(0, a, st, 1)];
    }
  }
  EXPECT_GT(differ, 0);
}

TEST(Sampler, MatchesReferenceGreedyAndFollowsEgoPlan) {
  Fixture f(test::small_arch());
  SamplerOptions o = small_options();
  o.greedy = true;
  Sampler s(f.model, o);
  ASSERT_TRUE(s.setup_status().is_ok());
  const test::TestScene sc =
      test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 12);
  ASSERT_TRUE(s.prepare(sc.input(1)).is_ok());
  ASSERT_TRUE(s.run_parallel().is_ok());
  const SamplerOutput& out = s.output();
  for (int g = 0; g < o.groups; ++g) {
    check_against_reference(f.model, sc, s, g, 0, true);
    // The ego's tokens are the rolling match of the group's plan.
    std::vector<int> tok(o.future_steps);
    std::vector<Pose> ends(o.future_steps);
    match_trajectory(f.vocab, sc.poses[(o.history_steps - 1) * sc.agents],
                     &sc.ego_plan[g * o.future_steps], o.future_steps, tok.data(), ends.data());
    for (int st = 0; st < o.future_steps; ++st) {
      for (int b = 0; b < o.rollouts; ++b) {
        EXPECT_EQ(out.tokens[out.token_index(g, 0, st, b)], tok[st]);
        // Greedy: every rollout of a group is the same.
        for (int a = 0; a < sc.agents; ++a) {
          EXPECT_EQ(out.tokens[out.token_index(g, a, st, b)],
                    out.tokens[out.token_index(g, a, st, 0)]);
        }
      }
      const std::size_t pi = out.pose_index(g, 0, 5 * st + 4, 0);
      EXPECT_NEAR(out.x[pi], ends[st].x, 1e-3);
      EXPECT_NEAR(out.y[pi], ends[st].y, 1e-3);
    }
  }
}

TEST(Sampler, FreeEgoAndInvalidAgent) {
  Fixture f(test::small_arch());
  SamplerOptions o = small_options();
  o.ego = EgoMode::kFree;
  Sampler s(f.model, o);
  test::TestScene sc = test::make_scene(f.vocab, 4, o.history_steps, o.future_steps, o.groups, 13);
  sc.valid[(o.history_steps - 1) * 4 + 2] = 0;  // agent 2 gone at the last history step
  sc.ego_plan.clear();
  ASSERT_TRUE(s.prepare(sc.input(5)).is_ok());
  ASSERT_TRUE(s.run_serial().is_ok());
  const SamplerOutput& out = s.output();
  EXPECT_FALSE(out.simulated[2]);
  for (int st = 0; st < o.future_steps; ++st) {
    EXPECT_EQ(out.tokens[out.token_index(1, 2, st, 1)], -1);
    EXPECT_GE(out.tokens[out.token_index(1, 0, st, 1)], 0);
    EXPECT_LE(out.log_lik[out.token_index(1, 0, st, 1)], 0.0f);
  }
  check_against_reference(f.model, sc, s, 1, 2, false);
}

struct Snapshot {
  std::vector<std::int32_t> tokens;
  std::vector<float> ll, x, y, h;
};

Snapshot snapshot(const Sampler& s) {
  const SamplerOutput& o = s.output();
  const std::size_t n = static_cast<std::size_t>(o.groups) * o.agents * o.steps * o.rollouts;
  return {{o.tokens, o.tokens + n},
          {o.log_lik, o.log_lik + n},
          {o.x, o.x + 5 * n},
          {o.y, o.y + 5 * n},
          {o.heading, o.heading + 5 * n}};
}

bool same_bits(const Snapshot& a, const Snapshot& b) {
  auto eq = [](const auto& u, const auto& v) {
    return u.size() == v.size() && std::memcmp(u.data(), v.data(), u.size() * sizeof(u[0])) == 0;
  };
  return eq(a.tokens, b.tokens) && eq(a.ll, b.ll) && eq(a.x, b.x) && eq(a.y, b.y) && eq(a.h, b.h);
}

TEST(Sampler, BitIdenticalAcrossThreadsAndOrder) {
  Fixture f(test::small_arch());
  SamplerOptions o = small_options();
  o.groups = 5;
  o.record_logits = false;
  const test::TestScene sc =
      test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 14);
  Snapshot serial;
  {
    SamplerOptions o1 = o;
    o1.workers = 1;
    Sampler s(f.model, o1);
    ASSERT_TRUE(s.prepare(sc.input(9)).is_ok());
    ASSERT_TRUE(s.run_serial().is_ok());
    serial = snapshot(s);
  }
  Sampler s(f.model, o);
  for (int threads : {1, 2}) {
    ASSERT_TRUE(s.prepare(sc.input(9)).is_ok());
    tbb::task_arena arena(threads);
    Status st;
    arena.execute([&] { st = s.run_parallel(); });
    ASSERT_TRUE(st.is_ok());
    EXPECT_TRUE(same_bits(serial, snapshot(s))) << threads << " threads";
  }
  // Groups from two plain threads, in reverse order.
  ASSERT_TRUE(s.prepare(sc.input(9)).is_ok());
  std::thread t1([&] {
    for (int g = o.groups - 1; g >= 0; g -= 2) (void)s.run_group(g);
  });
  std::thread t2([&] {
    for (int g = o.groups - 2; g >= 0; g -= 2) (void)s.run_group(g);
  });
  t1.join();
  t2.join();
  EXPECT_TRUE(same_bits(serial, snapshot(s)));
  // A different seed changes the draws.
  ASSERT_TRUE(s.prepare(sc.input(10)).is_ok());
  ASSERT_TRUE(s.run_serial().is_ok());
  EXPECT_FALSE(same_bits(serial, snapshot(s)));
}

// Greedy logits of every group, step, rollout and agent of one serial run
// with the given dense kernels and bf16 request; *isa_used and *bf16_used report
// what the sampler chose.
std::vector<float> greedy_logits(const Fixture& f, SamplerOptions o, const test::TestScene& sc,
                                 const char* isa, bool bf16, std::string* isa_used,
                                 bool* bf16_used) {
  o.greedy = true;
  o.isa = isa;
  o.bf16 = bf16;
  Sampler s(f.model, o);
  EXPECT_TRUE(s.setup_status().is_ok()) << isa;
  EXPECT_TRUE(s.prepare(sc.input(2)).is_ok());
  EXPECT_TRUE(s.run_serial().is_ok());
  *isa_used = s.isa();
  *bf16_used = s.bf16();
  const SamplerOutput& out = s.output();
  return std::vector<float>(out.logits, out.logits + static_cast<std::size_t>(o.groups) *
                                                         o.future_steps * o.rollouts * sc.agents *
                                                         out.vocab);
}

// prepare() in two parts, as the planner calls it: the same results; the
// second part alone, or after a failed first, is refused.
TEST(Sampler, PrepareInTwoPartsIsPrepare) {
  Fixture f(test::small_arch());
  SamplerOptions o = small_options();
  o.record_logits = false;
  const test::TestScene sc =
      test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 23);
  const SamplerInput in = sc.input(11);
  Sampler s(f.model, o);
  EXPECT_EQ(s.prepare_plan(in.ego_plan).code(), StatusCode::kInvalidInput);
  ASSERT_TRUE(s.prepare(in).is_ok());
  ASSERT_TRUE(s.run_serial().is_ok());
  const Snapshot whole = snapshot(s);
  ASSERT_TRUE(s.prepare_shared(in).is_ok());
  ASSERT_TRUE(s.prepare_plan(in.ego_plan).is_ok());
  ASSERT_TRUE(s.run_serial().is_ok());
  EXPECT_TRUE(same_bits(whole, snapshot(s)));
  // A plan of the wrong size fails in the second part.
  ASSERT_TRUE(s.prepare_shared(in).is_ok());
  EXPECT_EQ(s.prepare_plan(in.ego_plan.subspan(1)).code(), StatusCode::kInvalidInput);
  // A bad first part leaves the second refused.
  SamplerInput bad = in;
  bad.agents = 0;
  EXPECT_FALSE(s.prepare_shared(bad).is_ok());
  EXPECT_EQ(s.prepare_plan(in.ego_plan).code(), StatusCode::kInvalidInput);
}

TEST(Sampler, IsaVariantsAgree) {
  Fixture f(test::small_arch());
  const SamplerOptions o = small_options();
  const test::TestScene sc =
      test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 15);
  std::vector<std::vector<float>> logits;
  for (const DenseKernels* k : usable_dense_kernels()) {
    std::string isa;
    bool bf16 = false;
    logits.push_back(greedy_logits(f, o, sc, k->isa, false, &isa, &bf16));
    EXPECT_EQ(isa, k->isa);
  }
  for (std::size_t v = 1; v < logits.size(); ++v) {
    for (std::size_t i = 0; i < logits[0].size(); ++i) {
      ASSERT_NEAR(logits[v][i], logits[0][i], 1e-4 * std::max(1.0f, std::abs(logits[0][i])));
    }
  }
}

// bf16 requested where it cannot run (any dense kernels but the AVX-512
// ones, which is also what a CPU without AVX512_BF16 gets): the sampler says
// so and its output is bit-identical to the float32 one. With the AVX-512
// kernels on a CPU that has the instructions, bf16 is in use and the logits
// move by bf16 rounding only.
TEST(Sampler, Bf16FallsBackToFloat32) {
  Fixture f(test::small_arch());
  const SamplerOptions o = small_options();
  const test::TestScene sc =
      test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 15);
  int checked = 0;
  for (const DenseKernels* k : usable_dense_kernels()) {
    const bool has_bf16 = std::string_view(k->isa) == "avx512" && find_bf16_linear() != nullptr;
    std::string isa;
    bool used = true;
    const std::vector<float> f32 = greedy_logits(f, o, sc, k->isa, false, &isa, &used);
    EXPECT_FALSE(used) << k->isa;
    const std::vector<float> req = greedy_logits(f, o, sc, k->isa, true, &isa, &used);
    EXPECT_EQ(used, has_bf16) << k->isa;
    ASSERT_EQ(f32.size(), req.size());
    if (!has_bf16) {
      EXPECT_EQ(std::memcmp(f32.data(), req.data(), sizeof(float) * f32.size()), 0) << k->isa;
      ++checked;
    } else {
      double worst = 0.0;
      for (std::size_t i = 0; i < f32.size(); ++i) {
        worst =
            std::max(worst, double(std::abs(req[i] - f32[i])) / std::max(1.0f, std::abs(f32[i])));
      }
      EXPECT_GT(worst, 0.0) << "bf16 in use but the logits did not move";
      EXPECT_LT(worst, 5e-2);
    }
  }
  EXPECT_GE(checked, 1) << "the baseline kernels are always usable";
}

// The draws follow the contract documented in sampler.hpp.
TEST(Sampler, DrawsFollowThePhiloxContract) {
  Fixture f(test::small_arch());
  const SamplerOptions o = small_options();
  Sampler s(f.model, o);
  const test::TestScene sc =
      test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 17);
  SamplerInput in = sc.input(0x123456789abcull);
  in.cycle = 7;
  ASSERT_TRUE(s.prepare(in).is_ok());
  ASSERT_TRUE(s.run_serial().is_ok());
  const SamplerOutput& out = s.output();
  const int A = sc.agents, V = out.vocab, K = o.future_steps;
  for (int g = 0; g < o.groups; ++g) {
    for (int b = 0; b < o.rollouts; ++b) {
      for (int a = 1; a < A; ++a) {
        for (int st = 0; st < K; ++st) {
          using P = r123::Philox4x32;
          const P::key_type key = {{0x56789abcu ^ 0x656e6731u, 0x1234u}};
          const std::uint32_t r = static_cast<std::uint32_t>(g * o.rollouts + b);
          const P::ctr_type ctr = {
              {r, static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(st), 7u}};
          const float u = static_cast<float>(P()(ctr, key)[0] >> 8) * (1.0f / 16777216.0f);
          const float* l = out.logits + ((static_cast<std::size_t>(g) * K + st) * o.rollouts * A +
                                         static_cast<std::size_t>(b) * A + a) *
                                            V;
          std::vector<int> order(V);
          std::iota(order.begin(), order.end(), 0);
          std::stable_sort(order.begin(), order.end(), [&](int p, int q) { return l[p] > l[q]; });
          double z = 0;
          for (int c = 0; c < o.top_k; ++c) z += std::exp(l[order[c]] - l[order[0]]);
          double acc = 0;
          int expect = order[o.top_k - 1];
          for (int c = 0; c < o.top_k; ++c) {
            acc += std::exp(l[order[c]] - l[order[0]]);
            if (u * z < acc) {
              expect = order[c];
              break;
            }
          }
          EXPECT_EQ(out.tokens[out.token_index(g, a, st, b)], expect);
        }
      }
    }
  }
}

TEST(Sampler, RejectsBadOptionsAndInputs) {
  Fixture f(test::small_arch());
  SamplerOptions o = small_options();
  o.temperature = 0.0f;
  EXPECT_NE(Sampler(f.model, o).setup_status().message().find("temperature"),
            std::string_view::npos);
  o = small_options();
  o.isa = "sse9";
  EXPECT_NE(Sampler(f.model, o).setup_status().message().find("isa"), std::string_view::npos);
  o = small_options();
  Sampler s(f.model, o);
  EXPECT_FALSE(s.run_group(0).is_ok());  // before prepare
  test::TestScene sc = test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 16);
  SamplerInput in = sc.input(0);
  in.agents = 6;
  EXPECT_EQ(s.prepare(in).code(), StatusCode::kOversizedInput);
  sc.tokens[2] = 1000;
  EXPECT_NE(s.prepare(sc.input(0)).message().find("history_tokens[2]"), std::string_view::npos);
  sc = test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 16);
  sc.ego_plan.pop_back();
  EXPECT_NE(s.prepare(sc.input(0)).message().find("ego_plan"), std::string_view::npos);
  sc = test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 16);
  sc.map[0].type = 7;
  EXPECT_NE(s.prepare(sc.input(0)).message().find("map[0]"), std::string_view::npos);
  sc = test::make_scene(f.vocab, 5, o.history_steps, o.future_steps, o.groups, 16);
  ASSERT_TRUE(s.prepare(sc.input(0)).is_ok());
  EXPECT_FALSE(s.run_group(3).is_ok());
}

}  // namespace
}  // namespace aimppi::engine
