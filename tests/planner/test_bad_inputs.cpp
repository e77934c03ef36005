// Inputs found accepted silently from outside (issue 15): each now gets a
// named status or a diagnostic, and the planner stays usable afterwards.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "planner/road_scene.hpp"
#include "planner/scene_checks.hpp"

namespace aimppi {
namespace {

PlannerOptions interaction_options() {
  PlannerOptions o;
  o.method = Method::kOurs;
  o.prediction.model_path = testing::kModel;
  o.mppi.samples = 128;
  o.prediction.clusters = 2;
  o.prediction.rollouts = 4;
  o.execution.threads = 1;
  o.execution.chunk_samples = 64;
  return o;
}

std::vector<Control> controls_at_heading(const PlannerOptions& o, double heading) {
  Planner planner(o);
  testing::Road road;
  road.scene.ego.heading = heading;
  const Plan& p = planner.plan(road.scene);
  EXPECT_TRUE(p.status.is_ok()) << p.status.message();
  return p.controls;
}

void expect_same_controls(const std::vector<Control>& a, const std::vector<Control>& b,
                          const char* what) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t t = 0; t < a.size(); ++t) {
    ASSERT_EQ(a[t].accel, b[t].accel) << what << " at step " << t;
    ASSERT_EQ(a[t].steering_rate, b[t].steering_rate) << what << " at step " << t;
  }
}

// A heading is an angle: any number of whole turns added must not change
// the plan (it did: the heading was cast to float unwrapped).
TEST(BadInputs, HeadingIsWrappedBeforeTheFloatCast) {
  PlannerOptions tracking;
  tracking.mppi.samples = 256;
  tracking.execution.threads = 1;
  for (const PlannerOptions& o : {tracking, interaction_options()}) {
    const auto base = controls_at_heading(o, 0.1);
    expect_same_controls(base, controls_at_heading(o, 0.1 + 2.0 * M_PI * 1000.0), "+1000 turns");
    expect_same_controls(base, controls_at_heading(o, 0.1 - 2.0 * M_PI * 1e6), "-1e6 turns");
  }
  // 1e30 rad is the same angle as its remainder modulo 2 pi.
  expect_same_controls(controls_at_heading(tracking, std::remainder(1e30, 2.0 * M_PI)),
                       controls_at_heading(tracking, 1e30), "1e30");
}

TEST(BadInputs, WrapAngleKeepsTheFractionalTurn) {
  EXPECT_NEAR(detail::wrap_angle(0.1 + 2.0 * M_PI * 1e6), 0.1, 1e-8);
  EXPECT_NEAR(detail::wrap_angle(-3.0 * M_PI / 2.0), M_PI / 2.0, 1e-15);
  EXPECT_LE(std::fabs(detail::wrap_angle(1e30)), M_PI);
  EXPECT_TRUE(std::isnan(detail::wrap_angle(NAN)));
}

TEST(BadInputs, NonFiniteHeadingsAreRejected) {
  Planner planner(interaction_options());
  for (double bad : {NAN, INFINITY}) {
    testing::Road road;
    road.scene.ego.heading = bad;
    EXPECT_EQ(planner.plan(road.scene).status.code(), StatusCode::kInvalidInput);
    testing::Road r2;
    r2.scene.agents[0].history.back().heading = bad;
    const Plan& p = planner.plan(r2.scene);
    EXPECT_EQ(p.status.code(), StatusCode::kInvalidInput);
    EXPECT_TRUE(p.fallback);
    testing::Road r3;
    r3.scene.ego_history.assign(5, r3.scene.ego);
    r3.scene.ego_history[2].heading = bad;
    const Plan& q = planner.plan(r3.scene);
    EXPECT_EQ(q.status.code(), StatusCode::kInvalidInput);
    EXPECT_NE(std::string(q.status.message()).find("scene.ego_history[2]"), std::string::npos)
        << q.status.message();
  }
}

TEST(BadInputs, DuplicateAgentIdsAreInvalidInput) {
  Planner planner(interaction_options());
  testing::Road road;
  road.scene.agents[1].id = road.scene.agents[0].id;
  const Plan& p = planner.plan(road.scene);
  EXPECT_EQ(p.status.code(), StatusCode::kInvalidInput);
  EXPECT_TRUE(p.fallback);
  EXPECT_NE(std::string(p.status.message()).find("share id 10"), std::string::npos)
      << p.status.message();
  testing::Road good;
  EXPECT_TRUE(planner.plan(good.scene).status.is_ok());
}

TEST(BadInputs, MapWithOnlyDegenerateLanesIsEmptyInput) {
  Planner planner(interaction_options());
  testing::Road road;
  Map degenerate;
  Lane one_point, no_length;
  one_point.centerline = {{0.0, 0.0}};
  no_length.id = 1;
  no_length.centerline = {{5.0, 1.0}, {5.0, 1.0}, {5.0, 1.0}};
  degenerate.lanes = {one_point, no_length};
  road.scene.map = &degenerate;
  const Plan& p = planner.plan(road.scene);
  EXPECT_EQ(p.status.code(), StatusCode::kEmptyInput);
  EXPECT_TRUE(p.fallback);
  EXPECT_NE(std::string(p.status.message()).find("scene.map"), std::string::npos);
}

TEST(BadInputs, MoreClustersThanSamplesIsInvalidOption) {
  PlannerOptions o = interaction_options();
  o.mppi.samples = 4;
  o.prediction.clusters = 8;
  const Status s = o.validate();
  EXPECT_EQ(s.code(), StatusCode::kInvalidOption);
  EXPECT_NE(std::string(s.message()).find("prediction.clusters = 8"), std::string::npos)
      << s.message();
  Planner planner(o);
  EXPECT_EQ(planner.setup_status().code(), StatusCode::kInvalidOption);
  o.prediction.clusters = 4;
  EXPECT_TRUE(o.validate().is_ok());
}

// R / sigma beyond the risk kernel's domain (200) was accepted down to
// sigma = 0.01; the bound now follows the footprints (R = 2.56 m here).
TEST(BadInputs, SigmaBelowTheKernelDomainIsInvalidOption) {
  PlannerOptions o = interaction_options();
  o.risk.sigma = 0.0125;  // R / sigma = 204.8
  Planner small(o);
  EXPECT_EQ(small.setup_status().code(), StatusCode::kInvalidOption);
  EXPECT_NE(std::string(small.setup_status().message()).find("risk.sigma = 0.0125"),
            std::string::npos)
      << small.setup_status().message();
  o.risk.sigma = 0.013;  // 196.9
  Planner ok(o);
  EXPECT_TRUE(ok.setup_status().is_ok()) << ok.setup_status().message();
}

TEST(BadInputs, BadAgentSizesAreInvalidInput) {
  Planner planner(interaction_options());
  for (double bad : {0.0, -1.0, static_cast<double>(NAN)}) {
    testing::Road road;
    road.scene.agents[1].width = bad;
    const Plan& p = planner.plan(road.scene);
    EXPECT_EQ(p.status.code(), StatusCode::kInvalidInput) << bad;
    EXPECT_NE(std::string(p.status.message()).find("scene.agents[1]"), std::string::npos);
  }
}

TEST(BadInputs, BadLaneWidthsAndSpeedLimitsAreInvalidInput) {
  Planner planner(interaction_options());
  for (int which = 0; which < 4; ++which) {
    testing::Road road;
    Map map = *road.scene.map;
    const double bad[] = {static_cast<double>(NAN), 0.0, static_cast<double>(INFINITY), -1.0};
    (which < 2 ? map.lanes[0].width : map.lanes[0].speed_limit) = bad[which];
    road.scene.map = &map;
    const Plan& p = planner.plan(road.scene);
    EXPECT_EQ(p.status.code(), StatusCode::kInvalidInput) << which;
    EXPECT_TRUE(p.fallback);
    EXPECT_NE(std::string(p.status.message()).find("scene.map lane 0"), std::string::npos)
        << p.status.message();
  }
  testing::Road good;
  EXPECT_TRUE(planner.plan(good.scene).status.is_ok());
}

TEST(BadInputs, NonFiniteTimeIsInvalidInput) {
  Planner planner(interaction_options());
  testing::Road road;
  road.scene.time = INFINITY;
  const Plan& p = planner.plan(road.scene);
  EXPECT_EQ(p.status.code(), StatusCode::kInvalidInput);
  EXPECT_NE(std::string(p.status.message()).find("scene.time"), std::string::npos);
}

// An agent on top of the ego: nothing the plan does avoids the contact, but
// the plan says so.
TEST(BadInputs, AgentOverlappingTheEgoIsFlagged) {
  const PlannerOptions o = interaction_options();
  Planner planner(o);
  testing::Road road;
  const Plan& clear = planner.plan(road.scene);
  ASSERT_TRUE(clear.status.is_ok()) << clear.status.message();
  EXPECT_EQ(clear.diagnostics.overlapping_agents, 0);
  const double cx = road.scene.ego.x + o.vehicle.center_offset();
  for (auto& pose : road.scene.agents[0].history) {
    pose.x = cx + 1.0;
    pose.y = road.scene.ego.y + 0.5;
  }
  const Plan& p = planner.plan(road.scene);
  ASSERT_TRUE(p.status.is_ok()) << p.status.message();
  EXPECT_EQ(p.diagnostics.overlapping_agents, 1);
}

TEST(BadInputs, BoxOverlapTest) {
  const VehicleParams v;  // 4.8 x 2.0, box centre 1.4 m ahead of the rear axle
  const EgoState ego{0.0, 0.0, 0.0, 0.0, 0.0};
  auto agent = [](double x, double y, double heading) {
    AgentTrack a;
    a.length = 4.0;
    a.width = 2.0;
    a.history = {{x, y, heading, 0.0}};
    return a;
  };
  EXPECT_TRUE(detail::boxes_overlap(v, ego, agent(1.4, 0.0, 0.0)));
  EXPECT_TRUE(detail::boxes_overlap(v, ego, agent(1.4 + 4.3, 0.0, 0.0)));   // 0.1 m overlap
  EXPECT_FALSE(detail::boxes_overlap(v, ego, agent(1.4 + 4.5, 0.0, 0.0)));  // 0.1 m gap
  EXPECT_FALSE(detail::boxes_overlap(v, ego, agent(1.4, 2.1, 0.0)));
  // Turned 45 degrees above the ego's left side (y = 1): its lowest corner
  // lies (2 + 1) / sqrt(2) below its centre, at x = 1.4 - 1 / sqrt(2).
  const double reach = (2.0 + 1.0) / std::sqrt(2.0);
  EXPECT_TRUE(detail::boxes_overlap(v, ego, agent(1.4, 1.0 + reach - 0.05, M_PI / 4)));
  EXPECT_FALSE(detail::boxes_overlap(v, ego, agent(1.4, 1.0 + reach + 0.05, M_PI / 4)));
}

}  // namespace
}  // namespace aimppi
