// The SUMO bridge: the scenarios' networks, episodes (the bicycle is the
// truth, the drivers start where the scenario puts them, runs repeat), what
// the cooperativeness knob does, and bad input (a missing or malformed
// network, an unknown ego, SUMO ending the simulation mid-episode).
#include <gtest/gtest.h>
#include <libsumo/libsumo.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/sumo.hpp"

namespace aimppi::sim::sumo {
namespace {

namespace fs = std::filesystem;

bool have_sumo() {
  return std::system("command -v netconvert >/dev/null 2>&1") == 0;
}

#define REQUIRE_SUMO()                                                              \
  if (!have_sumo())                                                                 \
  GTEST_SKIP() << "SUMO's netconvert is not installed: the bridge cannot run here " \
                  "(scripts/setup.sh --with-sumo installs it)"

std::string work_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("aimppi_test_sumo_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d.string();
}

Scenario scenario_of(ScenarioKind kind, double coop, std::uint64_t seed = 1003,
                     double time_limit = 0.0) {
  ScenarioConfig c = default_config(kind);
  c.seed = seed;
  c.agents.cooperativeness = {coop, coop};
  if (time_limit > 0.0) c.time_limit = time_limit;
  Scenario sc;
  EXPECT_TRUE(build_scenario(c, &sc));
  return sc;
}

// Keeps a constant control; runs `hook` before step `at`.
class Steady final : public EgoController {
 public:
  Steady(int at = -1, std::function<void()> hook = {}) : at_(at), hook_(std::move(hook)) {}
  std::string name() const override { return "steady"; }
  Status reset(const EgoTask&, std::uint64_t) override { return Status::ok(); }
  Status act(const Observation& obs, Control* u, ControllerReport*) override {
    if (obs.step == at_ && hook_) hook_();
    seen_ = obs.agents->size();
    *u = Control{0.0, 0.0};
    return Status::ok();
  }
  std::size_t seen_ = 0;

 private:
  int at_;
  std::function<void()> hook_;
};

TEST(SumoOptions, ValidateNamesTheField) {
  SumoOptions o;
  EXPECT_TRUE(o.validate());
  o.observe_range = 0.0;
  const Status s = o.validate();
  EXPECT_EQ(s.code(), StatusCode::kInvalidOption);
  EXPECT_NE(std::string(s.message()).find("observe-range"), std::string::npos) << s.message();
  o = SumoOptions();
  o.driver_sigma = std::nan("");
  EXPECT_FALSE(o.validate());
  o = SumoOptions();
  o.lateral_resolution = 0.05;
  EXPECT_FALSE(o.validate());
}

TEST(SumoDriverType, CooperativenessTurnsTheGiveWayKnobs) {
  const AgentParams p;
  const auto get = [](const Attributes& a, const std::string& k) {
    for (const auto& [key, v] : a) {
      if (key == k) return std::stod(v);
    }
    ADD_FAILURE() << "no " << k;
    return 0.0;
  };
  const Attributes lo = driver_type(0.0, p, 0.2), hi = driver_type(1.0, p, 0.2);
  EXPECT_LT(get(lo, "lcCooperative"), get(hi, "lcCooperative"));
  EXPECT_LT(get(lo, "emergencyDecel"), get(hi, "emergencyDecel"));
  EXPECT_LT(get(lo, "decel"), get(hi, "decel"));
  EXPECT_GT(get(lo, "jmIgnoreJunctionFoeProb"), get(hi, "jmIgnoreJunctionFoeProb"));
  EXPECT_GT(get(lo, "actionStepLength"), get(hi, "actionStepLength"));
  // Car following does not depend on c.
  EXPECT_EQ(get(lo, "tau"), get(hi, "tau"));
  EXPECT_EQ(get(lo, "minGap"), get(hi, "minGap"));
  EXPECT_EQ(get(lo, "maxSpeed"), get(hi, "maxSpeed"));
}

TEST(SumoEpisode, DriversStartWhereTheScenarioPutsThemAndTheBicycleIsTheTruth) {
  REQUIRE_SUMO();
  for (ScenarioKind kind :
       {ScenarioKind::kAdjacentMerge, ScenarioKind::kOnrampMerge, ScenarioKind::kLeftTurn}) {
    SCOPED_TRACE(std::string(to_string(kind)));
    const Scenario sc = scenario_of(kind, 0.5, 1003, 2.0);
    SumoOptions o;
    o.work_dir = work_dir("start");
    Steady ctrl;
    SumoEpisode ep;
    ASSERT_TRUE(run_scenario(sc, ctrl, RunOptions(), o, 1, &ep)) << ep.error;
    ASSERT_EQ(ep.log.num_steps, 21);
    ASSERT_EQ(ep.log.num_agents, static_cast<int>(sc.agents.size()));
    EXPECT_GT(ctrl.seen_, 0u);
    for (int i = 0; i < ep.log.num_agents; ++i) {
      const std::int32_t id = ep.log.agent_ids[i];
      ASSERT_GE(id, 1);
      const AgentSpec& a = sc.agents[static_cast<std::size_t>(id - 1)];
      const Point2 want = sc.road.find(a.lane_id)->center.point_at(a.s0);
      const AgentPose& got = ep.log.agent(0, i);
      EXPECT_NEAR(got.x, want.x, 0.3) << "agent " << id;
      EXPECT_NEAR(got.y, want.y, 0.3) << "agent " << id;
      EXPECT_NEAR(got.speed, a.v0, 0.05) << "agent " << id;
    }
    // The ego is the bicycle: step_bicycle from the start, no SUMO in between.
    EgoState s = sc.ego_start;
    for (int k = 1; k < ep.log.num_steps; ++k) {
      s = step_bicycle(sc.vehicle, s, Control{0.0, 0.0}, 0.1, nullptr);
      EXPECT_EQ(ep.log.ego[k].x, s.x);
      EXPECT_EQ(ep.log.ego[k].y, s.y);
    }
    // The map: SUMO's lanes near the route, with successors; the route starts
    // near the ego.
    EXPECT_GE(ep.map.lanes.size(), 2u);
    bool any_successor = false;
    for (const Lane& l : ep.map.lanes) any_successor = any_successor || !l.successors.empty();
    EXPECT_TRUE(any_successor);
    const Box eb = ego_box(sc.vehicle, sc.ego_start);
    EXPECT_LT(std::abs(ep.scenario.ego_route.project({eb.x, eb.y}).d), 4.0);
    fs::remove_all(o.work_dir);
  }
}

TEST(SumoEpisode, TheLeftTurnMapHasTheTurnAndTheOncomingLane) {
  REQUIRE_SUMO();
  const Scenario sc = scenario_of(ScenarioKind::kLeftTurn, 0.5, 1003, 1.0);
  SumoOptions o;
  o.work_dir = work_dir("map");
  Steady ctrl;
  SumoEpisode ep;
  ASSERT_TRUE(run_scenario(sc, ctrl, RunOptions(), o, 1, &ep)) << ep.error;
  bool turn = false, oncoming = false;
  for (const Lane& l : ep.map.lanes) {
    turn = turn || l.type == LaneType::kTurn;
    oncoming = oncoming || l.type == LaneType::kOncoming;
  }
  EXPECT_TRUE(turn);
  EXPECT_TRUE(oncoming);
  // The route runs through every piece of the turn (SUMO splits it where a
  // turning car waits): each turn lane's points lie on it.
  for (const Lane& l : ep.map.lanes) {
    if (l.type != LaneType::kTurn) continue;
    for (const Point2& p : l.centerline) {
      EXPECT_LT(std::abs(ep.scenario.ego_route.project(p).d), 0.05) << "turn lane " << l.id;
    }
  }
  fs::remove_all(o.work_dir);
}

TEST(SumoEpisode, RepeatsBitForBit) {
  REQUIRE_SUMO();
  const Scenario sc = scenario_of(ScenarioKind::kOnrampMerge, 0.3, 1004, 4.0);
  SumoEpisode a, b;
  for (SumoEpisode* ep : {&a, &b}) {
    SumoOptions o;
    o.work_dir = work_dir("repeat");
    auto ctrl = make_policy(PolicyKind::kGapAccept, default_policy_options(PolicyKind::kGapAccept));
    ASSERT_TRUE(run_scenario(sc, *ctrl, RunOptions(), o, 7, ep)) << ep->error;
    fs::remove_all(o.work_dir);
  }
  ASSERT_EQ(a.log.agents.size(), b.log.agents.size());
  for (std::size_t i = 0; i < a.log.agents.size(); ++i) {
    ASSERT_EQ(a.log.agents[i].x, b.log.agents[i].x) << i;
    ASSERT_EQ(a.log.agents[i].speed, b.log.agents[i].speed) << i;
  }
}

// What the knob does: an ego that commits as if every driver yields is hit by
// drivers that do not give way and gets through those that do.
TEST(SumoEpisode, OverconfidenceIsPunishedByUncooperativeDrivers) {
  REQUIRE_SUMO();
  for (ScenarioKind kind : {ScenarioKind::kAdjacentMerge, ScenarioKind::kOnrampMerge}) {
    SCOPED_TRACE(std::string(to_string(kind)));
    for (double c : {0.0, 1.0}) {
      const Scenario sc = scenario_of(kind, c, 1003);
      SumoOptions o;
      o.work_dir = work_dir("overconfident");
      auto ctrl = make_policy(PolicyKind::kOverconfident,
                              default_policy_options(PolicyKind::kOverconfident));
      SumoEpisode ep;
      ASSERT_TRUE(run_scenario(sc, *ctrl, RunOptions(), o, 1, &ep)) << ep.error;
      const Metrics m = compute_metrics(ep.scenario, ep.log);
      EXPECT_EQ(m.collision, c == 0.0) << "c = " << c;
      EXPECT_EQ(m.task_done, c == 1.0) << "c = " << c;
      fs::remove_all(o.work_dir);
    }
  }
}

TEST(SumoBadInput, AMissingNetworkIsNamed) {
  REQUIRE_SUMO();
  Steady ctrl;
  SumoEpisode ep;
  NetworkRun net;
  net.net = "/nonexistent/road.net.xml";
  SumoOptions o;
  o.work_dir = work_dir("missing");
  const Status s = run_network(net, ctrl, RunOptions(), o, 1, &ep);
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(std::string(s.message()).find("/nonexistent/road.net.xml"), std::string::npos)
      << s.message();
  fs::remove_all(o.work_dir);
}

TEST(SumoBadInput, AMalformedNetworkGivesSumosReason) {
  REQUIRE_SUMO();
  const std::string dir = work_dir("malformed");
  fs::create_directories(dir);
  const std::string path = dir + "/bad.net.xml";
  std::ofstream(path) << "<net version=\"1.9\"><edge id=\"x\"><lane id=";
  Steady ctrl;
  SumoEpisode ep;
  NetworkRun net;
  net.net = path;
  SumoOptions o;
  o.work_dir = dir;
  const Status s = run_network(net, ctrl, RunOptions(), o, 1, &ep);
  ASSERT_FALSE(s);
  EXPECT_NE(std::string(s.message()).find("could not start"), std::string::npos) << s.message();
  EXPECT_EQ(std::string(s.message()).find("Process Error"), std::string::npos) << s.message();
  fs::remove_all(dir);
}

TEST(SumoBadInput, AnUnknownEgoIsNamed) {
  REQUIRE_SUMO();
  const Scenario sc = scenario_of(ScenarioKind::kAdjacentMerge, 0.5);
  SumoOptions o;
  o.work_dir = work_dir("ego");
  NetworkFiles files;
  ASSERT_TRUE(write_scenario_network(sc, o, &files));
  NetworkRun net;
  net.net = files.net;
  net.routes = files.routes;
  net.ego_id = "nobody";
  o.depart_timeout = 1.0;
  Steady ctrl;
  SumoEpisode ep;
  const Status s = run_network(net, ctrl, RunOptions(), o, 1, &ep);
  EXPECT_EQ(s.code(), StatusCode::kInvalidInput);
  EXPECT_NE(std::string(s.message()).find("'nobody'"), std::string::npos) << s.message();
  fs::remove_all(o.work_dir);
}

TEST(SumoBadInput, NetconvertMissingIsNamed) {
  const Scenario sc = scenario_of(ScenarioKind::kAdjacentMerge, 0.5);
  SumoOptions o;
  o.work_dir = work_dir("netconvert");
  o.netconvert = "/nonexistent/netconvert";
  NetworkFiles files;
  const Status s = write_scenario_network(sc, o, &files);
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(std::string(s.message()).find("/nonexistent/netconvert"), std::string::npos)
      << s.message();
  fs::remove_all(o.work_dir);
}

// SUMO going away mid-episode: a named error and the log up to there.
TEST(SumoBadInput, SumoEndingMidEpisodeKeepsThePartialLog) {
  REQUIRE_SUMO();
  for (int how = 0; how < 2; ++how) {
    SCOPED_TRACE(how == 0 ? "simulation closed" : "ego removed");
    const Scenario sc = scenario_of(ScenarioKind::kAdjacentMerge, 0.5, 1003, 5.0);
    SumoOptions o;
    o.work_dir = work_dir("end");
    Steady ctrl(12, [how] {
      if (how == 0) {
        libsumo::Simulation::close();
      } else {
        libsumo::Vehicle::remove("ego");
      }
    });
    SumoEpisode ep;
    const Status s = run_scenario(sc, ctrl, RunOptions(), o, 1, &ep);
    ASSERT_FALSE(s);
    EXPECT_EQ(std::string(s.message()), ep.error);
    if (how == 1) {
      EXPECT_NE(ep.error.find("left the simulation"), std::string::npos) << ep.error;
    }
    EXPECT_GE(ep.log.num_steps, 13);
    EXPECT_LE(ep.log.num_steps, 14);
    EXPECT_EQ(ep.log.agents.size(), static_cast<std::size_t>(ep.log.num_steps) * ep.log.num_agents);
    EXPECT_EQ(ep.log.control.size(), static_cast<std::size_t>(ep.log.num_steps));
    const std::string npz = o.work_dir + "/partial.npz";
    EXPECT_TRUE(write_episode(npz, ep.scenario, ep.log, "{\"error\": \"test\"}"));
    EXPECT_TRUE(fs::exists(npz));
    fs::remove_all(o.work_dir);
  }
}

TEST(SumoNetworkRun, DrivesAVehicleOfTheRouteFile) {
  REQUIRE_SUMO();
  const Scenario sc = scenario_of(ScenarioKind::kOnrampMerge, 0.5);
  SumoOptions o;
  o.work_dir = work_dir("network");
  NetworkFiles files;
  ASSERT_TRUE(write_scenario_network(sc, o, &files));
  // A route file of the user's: a car on the main lane and one behind it.
  const std::string routes = o.work_dir + "/user.rou.xml";
  std::ofstream(routes) << "<routes><vType id=\"car\" sigma=\"0\"/>"
                           "<route id=\"main\" edges=\"MI MO\"/>"
                           "<vehicle id=\"other\" type=\"car\" route=\"main\" depart=\"0\" "
                           "departPos=\"120\" departSpeed=\"8\"/>"
                           "<vehicle id=\"me\" type=\"car\" route=\"main\" depart=\"1\" "
                           "departPos=\"150\" departSpeed=\"8\"/></routes>";
  NetworkRun net;
  net.net = files.net;
  net.routes = routes;
  net.ego_id = "me";
  net.time_limit = 3.0;
  Steady ctrl;
  SumoEpisode ep;
  // A list of route files: each must be readable, and a missing one is named.
  net.routes = routes + ",/nonexistent/more.rou.xml";
  const Status missing = run_network(net, ctrl, RunOptions(), o, 1, &ep);
  EXPECT_EQ(missing.code(), StatusCode::kIoError);
  EXPECT_NE(std::string(missing.message()).find("/nonexistent/more.rou.xml"), std::string::npos)
      << missing.message();
  net.routes = routes;
  ASSERT_TRUE(run_network(net, ctrl, RunOptions(), o, 1, &ep)) << ep.error;
  EXPECT_EQ(ep.log.num_steps, 31);
  EXPECT_EQ(ep.log.num_agents, 1);  // "other"
  const NetworkMetrics m = network_metrics(ep);
  EXPECT_GT(m.travelled_distance, 20.0);
  EXPECT_GT(m.route_progress, 0.0);
  EXPECT_FALSE(m.collision);
  fs::remove_all(o.work_dir);
}

}  // namespace
}  // namespace aimppi::sim::sumo
