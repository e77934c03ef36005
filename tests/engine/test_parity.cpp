// Parity with the PyTorch reference (python/aimppi/model) on the golden
// fixtures: tests/engine/fixtures/*.json in the format of
// tests/engine/fixtures/README.md (AIMPPI_FIXTURES_DIR overrides the folder).
// For each fixture, with the C++ engine:
//  - the map segments of the lanes and the rolling matching of the history
//    equal the reference's;
//  - the greedy rollout (ego teacher-forced) has the same tokens over the
//    whole horizon, logits within 1e-4 of PyTorch's relative to the row's
//    largest magnitude (at least 1), and the same log-likelihoods and poses;
//  - top-K sampling with the fixture's uniforms (ego forced, and ego free)
//    gives the same tokens, log-likelihoods and poses.
// The fixture's model file is looked up beside it, then in models/.
// Without fixtures the test is skipped (and says so) unless
// AIMPPI_PARITY_REQUIRED is set; once fixtures exist, any disagreement fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/dense.hpp"
#include "engine/map_tokens.hpp"
#include "engine/sampler.hpp"
#include "engine/tokens.hpp"

#ifndef AIMPPI_SOURCE_DIR
#define AIMPPI_SOURCE_DIR "."
#endif

namespace aimppi::engine {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kLogitTol = 1e-4;  // relative to the row's scale
constexpr double kPoseTol = 1e-3;   // m and rad (float32 world coordinates)
constexpr double kLogLikTol = 1e-4;
// bf16 products: logits relative to the row's scale (see check_fixture).
constexpr double kBf16LogitTol = 3e-2;  // measured 1.3e-2 on the shipped fixture

std::string fixtures_dir() {
  const char* env = std::getenv("AIMPPI_FIXTURES_DIR");
  return env ? env : AIMPPI_SOURCE_DIR "/tests/engine/fixtures";
}

std::vector<fs::path> fixtures() {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fixtures_dir(), ec)) {
    if (e.path().extension() == ".json") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

Pose pose(const json& p) {
  return {p[0].get<float>(), p[1].get<float>(), p[2].get<float>()};
}

double ll_value(const json& v) {
  const double x = v.get<double>();
  return x <= -1e29 ? -INFINITY : x;  // the exporter writes -inf as -1e30
}

struct Case {
  json j;
  Model model;
  int A = 0, h = 0, K = 0, R = 0, V = 0;
  std::vector<std::int32_t> htok;
  std::vector<Pose> hpose;
  std::vector<std::uint8_t> hvalid;
  std::vector<MapSegment> map;
  std::vector<Pose> plan;
  std::vector<float> uniforms;
};

// Runs the sampler on the fixture's inputs: rollouts of one group.
void run(const Case& c, bool greedy, bool forced, int rollouts, Sampler** out_sampler,
         std::unique_ptr<Sampler>* keep, bool bf16 = false) {
  SamplerOptions o;
  o.groups = 1;
  o.rollouts = rollouts;
  o.max_agents = c.A;
  o.max_map_segments = std::max<int>(1, static_cast<int>(c.map.size()));
  o.history_steps = c.h;
  o.future_steps = c.K;
  o.greedy = greedy;
  o.top_k = c.j["inputs"]["sampling"]["top_k"].get<int>();
  o.temperature = c.j["inputs"]["sampling"]["temperature"].get<float>();
  o.ego = forced ? EgoMode::kForced : EgoMode::kFree;
  o.record_logits = true;
  o.workers = 1;
  o.bf16 = bf16;
  *keep = std::make_unique<Sampler>(c.model, o);
  Sampler& s = **keep;
  ASSERT_TRUE(s.setup_status().is_ok()) << s.setup_status().message();
  SamplerInput in;
  in.agents = c.A;
  in.history_tokens = c.htok;
  in.history_poses = c.hpose;
  in.history_valid = c.hvalid;
  in.map = c.map;
  if (forced) in.ego_plan = c.plan;
  if (!greedy) in.uniforms = c.uniforms;
  const Status st = s.prepare(in);
  ASSERT_TRUE(st.is_ok()) << st.message();
  ASSERT_TRUE(s.run_serial().is_ok());
  *out_sampler = &s;
}

// Tokens, log-likelihoods and boundary poses of rollout b against `e`
// (arrays [A, K] / [A, K, 3] for this rollout).
int compare_rollout(const SamplerOutput& out, int b, const json& tokens, const json& loglik,
                    const json& boundary, const char* what) {
  int mismatches = 0;
  for (int a = 0; a < out.agents; ++a) {
    for (int k = 0; k < out.steps; ++k) {
      const int ct = out.tokens[out.token_index(0, a, k, b)];
      const int pt = tokens[a][k].get<int>();
      if (ct != pt) {
        ++mismatches;
        ADD_FAILURE() << what << ": token differs at rollout " << b << ", agent " << a << ", step "
                      << k << ": C++ " << ct << ", PyTorch " << pt;
        continue;
      }
      const double pl = ll_value(loglik[a][k]), cl = out.log_lik[out.token_index(0, a, k, b)];
      if (std::isinf(pl)) {
        EXPECT_TRUE(std::isinf(cl) && cl < 0) << what << " log-likelihood " << a << "/" << k;
      } else {
        EXPECT_NEAR(cl, pl, kLogLikTol * std::max(1.0, std::abs(pl)))
            << what << " log-likelihood " << a << "/" << k;
      }
      if (mismatches == 0) {
        const std::size_t pi = out.pose_index(0, a, 5 * k + 4, b);
        const json& p = boundary[a][k];
        EXPECT_NEAR(out.x[pi], p[0].get<double>(), kPoseTol) << what << " x " << a << "/" << k;
        EXPECT_NEAR(out.y[pi], p[1].get<double>(), kPoseTol) << what << " y " << a << "/" << k;
        EXPECT_NEAR(std::remainder(out.heading[pi] - p[2].get<double>(), 2 * M_PI), 0.0, kPoseTol)
            << what << " heading " << a << "/" << k;
      }
    }
  }
  return mismatches;
}

void check_fixture(const fs::path& path) {
  SCOPED_TRACE(path.string());
  Case c;
  {
    std::ifstream f(path);
    ASSERT_TRUE(f.good());
    c.j = json::parse(f, nullptr, false);
    ASSERT_FALSE(c.j.is_discarded()) << "not valid JSON";
  }
  const json& j = c.j;
  ASSERT_EQ(j.value("format", ""), "aimppi-garpm-fixture");
  const std::string model_name = j["model"].get<std::string>();
  fs::path mpath = path.parent_path() / model_name;
  if (!fs::exists(mpath)) mpath = fs::path(AIMPPI_SOURCE_DIR) / "models" / model_name;
  const Status ms = Model::load(mpath.string(), &c.model);
  ASSERT_TRUE(ms.is_ok()) << ms.message();
  const ModelArch& arch = c.model.arch();
  ASSERT_EQ(arch.vocab, j["arch"]["vocab"].get<int>()) << "fixture and model disagree";
  ASSERT_EQ(arch.d, j["arch"]["d"].get<int>()) << "fixture and model disagree";
  Vocabulary vocab;
  ASSERT_TRUE(Vocabulary::create(c.model.weights().vocab_poses, arch.vocab, arch.token_box_length,
                                 arch.token_box_width, &vocab)
                  .is_ok());
  const json& in = j["inputs"];
  const json& ex = j["expected"];
  c.A = static_cast<int>(in["history_poses"].size());
  c.h = in["sampling"]["history_tokens"].get<int>();
  c.K = in["sampling"]["steps"].get<int>();
  c.R = in["sampling"]["rollouts"].get<int>();
  c.V = arch.vocab;

  // Map segments of the lanes.
  std::vector<MapSegment> seg(4096);
  int count = 0;
  for (const json& lane : in["lanes"]) {
    std::vector<double> x, y;
    for (const json& p : lane["points"]) {
      x.push_back(p[0].get<double>());
      y.push_back(p[1].get<double>());
    }
    ASSERT_TRUE(segment_polyline(x.data(), y.data(), static_cast<int>(x.size()),
                                 lane["type"].get<int>(), 0.0, 0.0, seg, &count)
                    .is_ok());
  }
  const json& em = ex["map_segments"];
  ASSERT_EQ(count, static_cast<int>(em["pose"].size())) << "map segment count";
  for (int s = 0; s < count; ++s) {
    const MapSegment& m = seg[s];
    const double tol = 1e-4 + 1e-6 * std::abs(m.x) + 1e-6 * std::abs(m.y);
    EXPECT_NEAR(m.x, em["pose"][s][0].get<double>(), tol) << "segment " << s;
    EXPECT_NEAR(m.y, em["pose"][s][1].get<double>(), tol) << "segment " << s;
    EXPECT_NEAR(std::remainder(m.heading - em["pose"][s][2].get<double>(), 2 * M_PI), 0.0, 1e-4);
    EXPECT_NEAR(m.mid_x, em["mid"][s][0].get<double>(), tol);
    EXPECT_NEAR(m.mid_y, em["mid"][s][1].get<double>(), tol);
    for (int q = 0; q < 4; ++q) EXPECT_NEAR(m.features[q], em["feat"][s][q].get<double>(), 1e-4);
    EXPECT_EQ(m.type, em["type"][s].get<int>());
  }
  // The engine runs on the reference's map tokens (each check on its own).
  for (int s = 0; s < count; ++s) {
    MapSegment m;
    m.x = em["pose"][s][0].get<float>();
    m.y = em["pose"][s][1].get<float>();
    m.heading = em["pose"][s][2].get<float>();
    m.mid_x = em["mid"][s][0].get<float>();
    m.mid_y = em["mid"][s][1].get<float>();
    for (int q = 0; q < 4; ++q) m.features[q] = em["feat"][s][q].get<float>();
    m.type = em["type"][s].get<int>();
    c.map.push_back(m);
  }

  // Rolling matching of the history.
  for (int a = 0; a < c.A; ++a) {
    std::vector<Pose> traj;
    std::vector<std::uint8_t> valid;
    for (const json& p : in["history_poses"][a]) {
      traj.push_back(pose(p));
      valid.push_back(std::isfinite(traj.back().x) ? 1 : 0);
    }
    std::vector<int> tok(c.h);
    std::vector<Pose> rec(c.h);
    std::vector<std::uint8_t> ok(c.h);
    int n = 0;
    ASSERT_TRUE(tokenize(vocab, traj, valid, 0, tok, rec, ok, &n).is_ok());
    ASSERT_EQ(n, c.h);
    for (int t = 0; t < c.h; ++t) {
      EXPECT_EQ(tok[t], ex["history_tokens"][a][t].get<int>()) << "history token " << a << "/" << t;
      const Pose r = pose(ex["history_recon"][a][t + 1]);
      EXPECT_NEAR(rec[t].x, r.x, kPoseTol);
      EXPECT_NEAR(rec[t].y, r.y, kPoseTol);
    }
  }
  // The engine's history input: the reference's tokens and reconstruction.
  for (int t = 0; t < c.h; ++t) {
    for (int a = 0; a < c.A; ++a) {
      const int k = ex["history_tokens"][a][t].get<int>();
      c.hvalid.push_back(k >= 0 ? 1 : 0);
      c.htok.push_back(k >= 0 ? k : 0);
      c.hpose.push_back(pose(ex["history_recon"][a][t + 1]));
    }
  }
  for (const json& p : in["ego_future_boundary_poses"]) c.plan.push_back(pose(p));
  for (const json& r : in["uniforms"]) {
    for (const json& a : r) {
      for (const json& u : a) c.uniforms.push_back(u.get<float>());
    }
  }
  ASSERT_EQ(static_cast<int>(c.plan.size()), c.K);
  ASSERT_EQ(c.uniforms.size(), static_cast<std::size_t>(c.R) * c.A * c.K);

  // Greedy, ego forced: tokens, logits, log-likelihoods, poses.
  Sampler* s = nullptr;
  std::unique_ptr<Sampler> keep;
  run(c, /*greedy=*/true, /*forced=*/true, 1, &s, &keep);
  ASSERT_NE(s, nullptr);
  const json& g = ex["greedy"];
  const int greedy_mismatches =
      compare_rollout(s->output(), 0, g["tokens"], g["loglik"], g["boundary_poses"], "greedy");
  double worst = 0.0;
  for (int a = 0; a < c.A; ++a) {
    for (int k = 0; k < c.K; ++k) {
      const float* cl = s->output().logits + (static_cast<std::size_t>(k) * c.A + a) * c.V;
      const json& pl = g["logits"][a][k];
      double scale = 1.0;
      for (int v = 0; v < c.V; ++v) scale = std::max(scale, std::abs(pl[v].get<double>()));
      for (int v = 0; v < c.V; ++v) {
        worst = std::max(worst, std::abs(cl[v] - pl[v].get<double>()) / scale);
      }
    }
  }
  EXPECT_LE(worst, kLogitTol) << "largest logit difference relative to the row's scale";

  // Top-K sampling with the fixture's uniforms, ego forced and ego free.
  int sampled_mismatches = 0;
  for (bool forced : {true, false}) {
    run(c, /*greedy=*/false, forced, c.R, &s, &keep);
    ASSERT_NE(s, nullptr);
    const json& e = ex[forced ? "sampled" : "sampled_free_ego"];
    for (int b = 0; b < c.R; ++b) {
      sampled_mismatches +=
          compare_rollout(s->output(), b, e["tokens"][b], e["loglik"][b], e["boundary_poses"][b],
                          forced ? "sampled" : "free ego");
    }
  }
  std::printf(
      "[ parity ] %s: %d agents, %d history + %d future steps, V = %d, %zu map segments: max "
      "rel. logit diff %.2e; token mismatches greedy %d, sampled %d (min_cdf_margin %.1e)\n",
      path.filename().c_str(), c.A, c.h, c.K, c.V, c.map.size(), worst, greedy_mismatches,
      sampled_mismatches, j.value("min_cdf_margin", 0.0));

  // bf16 products (issue 7), where the CPU has them: a measurement against
  // the same PyTorch (float32) fixtures. Greedy tokens are counted, not
  // required to match (a near-tie of the two best logits may flip under
  // bf16 rounding; after a flip the rollouts diverge, so logits are compared
  // only up to the first differing step). The logits must stay within
  // kBf16LogitTol of the row's scale.
  if (find_bf16_linear() == nullptr) {
    std::printf("[ parity ] bf16: not measured (this CPU has no AVX512_BF16)\n");
    return;
  }
  run(c, /*greedy=*/true, /*forced=*/true, 1, &s, &keep, /*bf16=*/true);
  ASSERT_NE(s, nullptr);
  ASSERT_TRUE(s->bf16());
  const SamplerOutput& bo = s->output();
  int first_diff = c.K, bf_greedy_mismatches = 0;
  for (int a = 0; a < c.A; ++a) {
    for (int k = 0; k < c.K; ++k) {
      if (bo.tokens[bo.token_index(0, a, k, 0)] != g["tokens"][a][k].get<int>()) {
        ++bf_greedy_mismatches;
        first_diff = std::min(first_diff, k);
      }
    }
  }
  double bf_worst = 0.0, bf_mean = 0.0;
  long cnt = 0;
  for (int a = 0; a < c.A; ++a) {
    for (int k = 0; k <= std::min(first_diff, c.K - 1); ++k) {
      const float* cl = bo.logits + (static_cast<std::size_t>(k) * c.A + a) * c.V;
      const json& pl = g["logits"][a][k];
      double scale = 1.0;
      for (int v = 0; v < c.V; ++v) scale = std::max(scale, std::abs(pl[v].get<double>()));
      for (int v = 0; v < c.V; ++v) {
        const double r = std::abs(cl[v] - pl[v].get<double>()) / scale;
        bf_worst = std::max(bf_worst, r);
        bf_mean += r;
        ++cnt;
      }
    }
  }
  bf_mean /= std::max<long>(cnt, 1);
  int bf_sampled_mismatches = 0;
  for (bool forced : {true, false}) {
    run(c, /*greedy=*/false, forced, c.R, &s, &keep, /*bf16=*/true);
    ASSERT_NE(s, nullptr);
    const json& e = ex[forced ? "sampled" : "sampled_free_ego"];
    for (int b = 0; b < c.R; ++b) {
      for (int a = 0; a < c.A; ++a) {
        for (int k = 0; k < c.K; ++k) {
          bf_sampled_mismatches += s->output().tokens[s->output().token_index(0, a, k, b)] !=
                                   e["tokens"][b][a][k].get<int>();
        }
      }
    }
  }
  std::printf(
      "[ parity ] bf16 %s: max rel. logit diff %.2e (mean %.2e) over steps 0..%d; greedy token "
      "mismatches %d of %d, sampled %d of %d\n",
      path.filename().c_str(), bf_worst, bf_mean, std::min(first_diff, c.K - 1),
      bf_greedy_mismatches, c.A * c.K, bf_sampled_mismatches, 2 * c.R * c.A * c.K);
  EXPECT_LE(bf_worst, kBf16LogitTol)
      << "bf16: largest logit difference relative to the row's scale";
}

TEST(Parity, GoldenFixtures) {
  const std::vector<fs::path> f = fixtures();
  if (f.empty()) {
    if (std::getenv("AIMPPI_PARITY_REQUIRED") != nullptr) {
      FAIL() << "no *.json fixtures in " << fixtures_dir();
    }
    GTEST_SKIP() << "no *.json fixtures in " << fixtures_dir()
                 << " yet (python -m aimppi.model.export writes them)";
  }
  for (const fs::path& p : f) check_fixture(p);
}

}  // namespace
}  // namespace aimppi::engine
