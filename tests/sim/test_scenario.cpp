// Scenario builders, the standard 20-run sets and the JSON descriptions:
// malformed input is an error naming the field and the constraint.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>

#include "aimppi/sim/scenario.hpp"

namespace aimppi::sim {
namespace {

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void expect_error(const std::string& json, const std::string& needle) {
  ScenarioConfig c;
  const Status s = scenario_from_json(json, &c);
  EXPECT_FALSE(s.is_ok()) << json;
  EXPECT_NE(s.message().find(needle), std::string_view::npos)
      << "message '" << s.message() << "' lacks '" << needle << "'";
}

TEST(ScenarioJson, ExamplesParseAndBuild) {
  for (const char* name : {"adjacent-merge", "onramp-merge", "left-turn"}) {
    const std::string text = read(std::string(AIMPPI_SCENARIO_DIR) + "/" + name + ".json");
    ASSERT_FALSE(text.empty()) << name;
    ScenarioConfig c;
    const Status s = scenario_from_json(text, &c);
    ASSERT_TRUE(s.is_ok()) << name << ": " << s.message();
    EXPECT_EQ(to_string(c.kind), name);
    Scenario sc;
    EXPECT_TRUE(build_scenario(c, &sc).is_ok()) << name;
  }
}

TEST(ScenarioJson, RoundTrip) {
  ScenarioConfig c = default_config(ScenarioKind::kLeftTurn);
  c.seed = 77;
  c.traffic.count = 5;
  c.agents.cooperativeness = {0.25, 0.75};
  ScenarioConfig back;
  ASSERT_TRUE(scenario_from_json(scenario_to_json(c), &back).is_ok());
  EXPECT_EQ(scenario_to_json(back), scenario_to_json(c));
}

TEST(ScenarioJson, ErrorsNameTheFieldAndTheConstraint) {
  expect_error("{\"scenario\": \"left-turn\", ", "not valid JSON");
  expect_error("[1, 2]", "must be an object");
  expect_error("{\"seed\": 3}", "scenario: missing");
  expect_error("{\"scenario\": \"u-turn\"}", "scenario = 'u-turn'");
  expect_error("{\"scenario\": \"left-turn\", \"geometry\": {\"turn_radus\": 9}}",
               "unknown field 'geometry.turn_radus'");
  expect_error("{\"scenario\": \"left-turn\", \"colour\": 1}", "unknown field 'colour'");
  expect_error("{\"scenario\": \"left-turn\", \"geometry\": {\"lane_width\": \"wide\"}}",
               "geometry.lane_width: must be a number");
  expect_error("{\"scenario\": \"left-turn\", \"geometry\": {\"lane_width\": 9}}",
               "geometry.lane_width = 9: must be in [2.8, 4.5]");
  expect_error("{\"scenario\": \"left-turn\", \"geometry\": {\"turn_radius\": 4}}",
               "geometry.turn_radius = 4");
  expect_error("{\"scenario\": \"adjacent-merge\", \"traffic\": {\"count\": 0}}",
               "traffic.count = 0: must be in [1, 12]");
  expect_error("{\"scenario\": \"adjacent-merge\", \"traffic\": {\"count\": 2.5}}",
               "traffic.count: must be an integer");
  expect_error("{\"scenario\": \"adjacent-merge\", \"agents\": {\"cooperativeness\": [0.5, 1.5]}}",
               "agents.cooperativeness = [0.5, 1.5]: must lie within [0, 1]");
  expect_error("{\"scenario\": \"adjacent-merge\", \"agents\": {\"time_headway\": [2, 1]}}",
               "agents.time_headway = [2, 1]: lower bound exceeds upper");
  expect_error("{\"scenario\": \"adjacent-merge\", \"agents\": {\"min_gap\": [1, 2, 3]}}",
               "agents.min_gap: must be a number or an array");
  expect_error(
      "{\"scenario\": \"onramp-merge\", \"geometry\": {\"ramp_length\": 16, "
      "\"ramp_radius\": 100}}",
      "geometry.ramp_length = 16");
  expect_error("{\"scenario\": \"adjacent-merge\", \"seed\": -4}", "seed: must be a non-negative");
  expect_error("{\"scenario\": \"adjacent-merge\", \"ego\": {\"target_speed\": 0}}",
               "ego.target_speed = 0: must be in (0, 25]");
  expect_error("{\"scenario\": \"adjacent-merge\", \"model\": {\"speed_floor\": 0}}",
               "model.speed_floor = 0: must be in (0, 5]");
  expect_error("{\"scenario\": \"adjacent-merge\", \"time_limit\": 1000}",
               "time_limit = 1000: must be in [1, 300]");
}

TEST(ScenarioJson, FamilyMustMatchTheRequestedOne) {
  ScenarioConfig c;
  const Status s = scenario_from_json("{\"scenario\": \"left-turn\"}",
                                      default_config(ScenarioKind::kOnrampMerge), &c);
  EXPECT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("does not match"), std::string_view::npos);
}

TEST(Scenario, InvalidConfigIsRejectedAndNothingIsBuilt) {
  ScenarioConfig c = default_config(ScenarioKind::kAdjacentMerge);
  c.agents.desired_speed = {0.0, 5.0};
  Scenario sc;
  sc.conflict_s = 123.0;
  const Status s = build_scenario(c, &sc);
  EXPECT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("agents.desired_speed"), std::string_view::npos);
  EXPECT_EQ(sc.conflict_s, 123.0);
}

TEST(Scenario, StandardRunsSpanCooperativeToNonCooperative) {
  for (auto kind :
       {ScenarioKind::kAdjacentMerge, ScenarioKind::kOnrampMerge, ScenarioKind::kLeftTurn}) {
    const auto runs = standard_runs(kind);
    ASSERT_EQ(runs.size(), 20u);
    EXPECT_DOUBLE_EQ(runs.front().agents.cooperativeness.lo, 1.0);
    EXPECT_DOUBLE_EQ(runs.back().agents.cooperativeness.hi, 0.0);
    for (std::size_t i = 1; i < runs.size(); ++i) {
      EXPECT_LT(runs[i].agents.cooperativeness.lo, runs[i - 1].agents.cooperativeness.lo);
      EXPECT_NE(runs[i].seed, runs[i - 1].seed);
    }
    Scenario sc;
    ASSERT_TRUE(build_scenario(runs[7], &sc).is_ok());
    for (const auto& a : sc.agents) EXPECT_DOUBLE_EQ(a.params.cooperativeness, 1.0 - 7.0 / 19.0);
  }
}

TEST(Scenario, WaitingGivesNoCueAndTheEdgeDoes) {
  ScenarioConfig c = default_config(ScenarioKind::kLeftTurn);
  c.geometry.hold_distance = 0.8;  // not above model.intent_distance (1 m)
  EXPECT_NE(c.validate().message().find("geometry.hold_distance"), std::string::npos);
  c = default_config(ScenarioKind::kLeftTurn);
  c.geometry.edge_distance = 1.2;  // not below it
  EXPECT_NE(c.validate().message().find("edge_distance"), std::string::npos);
}

TEST(Scenario, DrawnRunsKeepTheConfigAndSetSeeds) {
  const ScenarioConfig base = default_config(ScenarioKind::kOnrampMerge);
  const auto runs = drawn_runs(base, 3000, 100);
  ASSERT_EQ(runs.size(), 100u);
  EXPECT_EQ(runs[0].seed, 3000u);
  EXPECT_EQ(runs[99].seed, 3099u);
  EXPECT_DOUBLE_EQ(runs[5].agents.cooperativeness.lo, 0.0);
  EXPECT_DOUBLE_EQ(runs[5].agents.cooperativeness.hi, 1.0);
  Scenario sc;
  ASSERT_TRUE(build_scenario(runs[5], &sc).is_ok());
  double lo = 1.0, hi = 0.0;
  for (const auto& a : sc.agents) {
    lo = std::min(lo, a.params.cooperativeness);
    hi = std::max(hi, a.params.cooperativeness);
  }
  EXPECT_LT(lo, hi);  // one c per agent
}

TEST(Scenario, GeometryOfEachFamily) {
  Scenario sc;
  ASSERT_TRUE(build_scenario(default_config(ScenarioKind::kOnrampMerge), &sc).is_ok());
  // The ramp joins the main lane at the origin; the hold line keeps the box off it.
  EXPECT_NEAR(sc.ego_route.point_at(sc.conflict_s).x, 0.0, 1e-6);
  EXPECT_NEAR(sc.ego_route.point_at(sc.conflict_s).y, 0.0, 1e-6);
  EXPECT_LT(sc.hold_s, sc.conflict_s);
  const Point2 h = sc.ego_route.point_at(sc.hold_s);
  const Box hold_box{h.x, h.y, sc.ego_route.heading_at(sc.hold_s), 4.8, 2.0};
  EXPECT_FALSE(sc.road.find(1)->box_intrudes(hold_box));
  // Hold and edge lines 3 m and 0.5 m before the box first enters the main
  // lane's corridor (geometry.hold_distance, edge_distance).
  EXPECT_NEAR(sc.entry_s - sc.hold_s, 3.0, 1e-9);
  EXPECT_NEAR(sc.entry_s - sc.edge_s, 0.5, 1e-9);
  {
    const Point2 e = sc.ego_route.point_at(sc.entry_s + 0.05);
    EXPECT_TRUE(sc.road.find(1)->box_intrudes(
        Box{e.x, e.y, sc.ego_route.heading_at(sc.entry_s), 4.8, 2.0}));
  }
  for (const auto& a : sc.agents) {
    EXPECT_EQ(a.conflict.kind, ConflictKind::kMerge);
    EXPECT_DOUBLE_EQ(a.conflict.s_entry, sc.entry_s);
  }

  ASSERT_TRUE(build_scenario(default_config(ScenarioKind::kLeftTurn), &sc).is_ok());
  EXPECT_EQ(sc.road.lanes.size(), 6u);
  {
    // Pulled up past the stop line: allowed while the box is outside the
    // oncoming lane, where the hold point is the start itself.
    ScenarioConfig waiting = default_config(ScenarioKind::kLeftTurn);
    waiting.geometry.approach_length = -6.0;
    Scenario ws;
    ASSERT_TRUE(build_scenario(waiting, &ws).is_ok());
    const Box start{ws.ego_start.x, ws.ego_start.y + ws.vehicle.center_offset(),
                    ws.ego_start.heading, ws.vehicle.length, ws.vehicle.width};
    EXPECT_FALSE(ws.road.find(2)->box_intrudes(start));
    EXPECT_LT(ws.hold_s, ws.conflict_s);
    waiting.geometry.approach_length = -7.0;
    const Status s = build_scenario(waiting, &ws);
    EXPECT_EQ(s.code(), StatusCode::kInvalidOption);
    EXPECT_NE(s.message().find("oncoming lane"), std::string::npos) << s.message();
  }
  EXPECT_LT(sc.hold_s, sc.conflict_s);
  EXPECT_GT(sc.clear_s, sc.conflict_s);
  for (const auto& a : sc.agents) EXPECT_EQ(a.conflict.kind, ConflictKind::kCross);
  const Map map = sc.road.to_map();
  EXPECT_EQ(map.lanes.size(), 6u);
  EXPECT_EQ(map.lanes[0].successors.size(), 2u);

  ASSERT_TRUE(build_scenario(default_config(ScenarioKind::kAdjacentMerge), &sc).is_ok());
  EXPECT_EQ(sc.barriers.size(), 1u);
  EXPECT_EQ(static_cast<int>(sc.agents.size()), 12);
  EXPECT_DOUBLE_EQ(sc.start_offset, 3.5);
}

}  // namespace
}  // namespace aimppi::sim
