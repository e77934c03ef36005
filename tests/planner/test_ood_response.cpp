// The planner's response to agents outside the predictor's training ranges
// (docs/planner.md, "Outside the training ranges"), beyond the widened
// mixtures of test_ood.cpp: a flagged agent is also scored on its
// constant-velocity path (RiskOptions::ood_worst_case), and a fraction of
// the samples is drawn around a stop (MppiOptions::ood_stop_fraction).
// Neither acts on a scene without flagged agents.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "engine/model_weights.hpp"
#include "graph/cycle_graph.hpp"
#include "kernels/kernels.hpp"
#include "planner/interaction.hpp"
#include "planner/mppi_core.hpp"
#include "planner/ood.hpp"
#include "planner/ranges_model.hpp"
#include "planner/road_scene.hpp"

namespace aimppi::detail {
namespace {

using testing::Ranges;
using testing::RangesModel;

PlannerOptions options(const std::string& model) {
  PlannerOptions o;
  o.mppi.ood_stop_fraction = 0.125;  // (off by default)
  o.method = Method::kOurs;
  o.prediction.model_path = model;
  o.mppi.samples = 128;
  o.prediction.clusters = 2;
  o.prediction.rollouts = 8;
  o.execution.threads = 1;
  o.execution.chunk_samples = 32;
  return o;
}

// Ranges under which the road scene's 7 m/s agents are too slow: both flagged.
std::string flagging_ranges() {
  Ranges r;
  r.agent_speed_lo = 8.0;
  return r.json();
}

TEST(OodResponse, ConstantVelocityPoses) {
  Scene scene;
  AgentTrack a;
  a.history = {{0.0, 0.0, 0.0, 1.0}, {10.0, 5.0, M_PI / 2, 4.0}};
  scene.agents = {a, a};
  scene.agents[1].history.back() = {-3.0, 2.0, M_PI, 2.0};
  ConstantVelocity cv;
  cv.setup(3);
  const int index[2] = {1, 0};  // predicted agent 1 is scene agent 1
  cv.set(scene, index, 2, {2.0, 1.0});
  float x, y, c, s;
  cv.pose_at(1, 0.5, &x, &y, &c, &s);  // (-3, 2) - origin, 2 m/s towards -x
  EXPECT_NEAR(x, -6.0f, 1e-6f);
  EXPECT_NEAR(y, 1.0f, 1e-6f);
  EXPECT_NEAR(c, -1.0f, 1e-6f);
  EXPECT_NEAR(s, 0.0f, 1e-6f);
  cv.pose_at(2, 2.0, &x, &y, &c, &s);  // (10, 5) - origin, 4 m/s towards +y
  EXPECT_NEAR(x, 8.0f, 1e-5f);
  EXPECT_NEAR(y, 12.0f, 1e-5f);
  EXPECT_NEAR(c, 0.0f, 1e-6f);
  EXPECT_NEAR(s, 1.0f, 1e-6f);
}

// The sampled controls of one cycle, [step * samples + i], of a core with
// the given model and options on the road scene.
std::vector<float> sampled_accel(const PlannerOptions& o, int* flagged) {
  engine::Model model;
  EXPECT_TRUE(engine::Model::load(o.prediction.model_path, &model).is_ok());
  InteractionStage ia;
  EXPECT_TRUE(ia.setup(o, model, kernels::best_kernels(), 128, 1).is_ok());
  MppiCore core;
  core.setup(o, kernels::best_kernels());
  testing::Road road;
  CycleGraph graph(core, &ia, o, 1);
  EXPECT_TRUE(graph.prepare(road.scene).is_ok());
  for (int c = 0; c < core.chunk_count(); ++c) core.run_chunk(c);
  *flagged = ia.flagged_agents();
  std::vector<float> a;
  for (int k = 0; k < core.steps(); ++k) {
    for (int i = 0; i < core.samples(); ++i) a.push_back(core.sample_accel(k, i));
  }
  return a;
}

// With flagged agents the last 1/8 of the samples are drawn around braking
// at fallback.decel (3 m/s^2) from the ego's 7 m/s: the same perturbations
// 3 m/s^2 lower while the stop lasts (2.3 s; checked over the first 1.5 s,
// before a perturbed stop can come to rest, where the effective controls
// are clamped), the other samples unchanged.
// Without flagged agents, or with the fraction 0, no sample moves.
TEST(OodResponse, StopSamplesOnlyWhenFlagged) {
  const RangesModel flagging(flagging_ranges(), "stop"), inside(Ranges().json(), "stop_in");
  ASSERT_FALSE(flagging.path.empty());
  ASSERT_FALSE(inside.path.empty());
  int f_in = -1, f_out = -1, f_off = -1;
  const std::vector<float> in = sampled_accel(options(inside.path), &f_in);
  const std::vector<float> out = sampled_accel(options(flagging.path), &f_out);
  PlannerOptions off = options(flagging.path);
  off.mppi.ood_stop_fraction = 0.0;
  const std::vector<float> none = sampled_accel(off, &f_off);
  EXPECT_EQ(f_in, 0);
  EXPECT_EQ(f_out, 2);
  EXPECT_EQ(f_off, 2);
  ASSERT_EQ(in.size(), out.size());
  EXPECT_EQ(std::memcmp(in.data(), none.data(), in.size() * sizeof(float)), 0);
  const int samples = 128, first = samples - 16, steps = static_cast<int>(in.size()) / samples;
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < samples; ++i) {
      const std::size_t j = static_cast<std::size_t>(k) * samples + i;
      if (i < first) {
        ASSERT_EQ(out[j], in[j]) << "step " << k << " sample " << i;
      } else if (k < 15) {  // braking, and no perturbed stop has come to rest yet
        ASSERT_NEAR(out[j] - in[j], -3.0f, 1e-5f) << "step " << k << " sample " << i;
      }
    }
  }
}

// An agent flagged for its speed comes head-on in the ego's lane at 7 m/s,
// 30 m ahead: its constant-velocity path meets the ego within about 2 s.
// With the risk weights 0 and no stop samples both runs choose the same
// plan (checked), so the collision profiles differ only by the worst case:
// never lower, and near 1 where the paths meet. Not flagged, the scene's
// profile is the same with the worst case on or off.
TEST(OodResponse, WorstCaseScoresTheConstantVelocityPath) {
  const RangesModel flagging(flagging_ranges(), "worst"), inside(Ranges().json(), "worst_in");
  ASSERT_FALSE(flagging.path.empty());
  ASSERT_FALSE(inside.path.empty());
  testing::Road road;
  road.scene.agents.resize(1);
  auto& h = road.scene.agents[0].history;
  for (int k = 0; k < static_cast<int>(h.size()); ++k) {
    h[k] = {30.0 + 0.7 * (static_cast<int>(h.size()) - 1 - k), -3.5, M_PI, 7.0};
  }
  for (const std::string* model : {&flagging.path, &inside.path}) {
    Plan plans[2];
    for (int w = 0; w < 2; ++w) {
      PlannerOptions o = options(*model);
      o.risk.w_soft = 0.0;
      o.risk.w_hard = 0.0;
      o.risk.ood_worst_case = w == 1;
      o.mppi.ood_stop_fraction = 0.0;
      Planner planner(o);
      ASSERT_TRUE(planner.setup_status().is_ok()) << planner.setup_status().message();
      plans[w] = planner.plan(road.scene);
      ASSERT_TRUE(plans[w].status.is_ok()) << plans[w].status.message();
    }
    ASSERT_EQ(std::memcmp(plans[0].controls.data(), plans[1].controls.data(),
                          plans[0].controls.size() * sizeof(Control)),
              0);
    const auto& off = plans[0].diagnostics.collision_profile;
    const auto& on = plans[1].diagnostics.collision_profile;
    if (model == &inside.path) {
      EXPECT_EQ(std::memcmp(off.data(), on.data(), off.size() * sizeof(off[0])), 0);
      continue;
    }
    EXPECT_TRUE(plans[1].diagnostics.out_of_distribution);
    for (std::size_t k = 0; k < off.size(); ++k) EXPECT_GE(on[k], off[k]) << "step " << k + 1;
    EXPECT_GT(*std::max_element(on.begin(), on.end()), 0.9);
  }
}

}  // namespace
}  // namespace aimppi::detail
