// The bridge's options, the mapping of a driver's cooperativeness onto SUMO's
// vehicle-type attributes, and the SUMO networks of the project's scenarios
// (plain XML built with netconvert).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "aimppi/sim/sumo.hpp"
#include "sim/sumo/sumo_util.hpp"

extern char** environ;

namespace aimppi::sim::sumo {

namespace fs = std::filesystem;

const SumoField kSumoFields[5] = {
    {"observe-range", &SumoOptions::observe_range, 0.0, 1000.0, true, "m",
     "vehicles this close to the ego are observed"},
    {"map-range", &SumoOptions::map_range, 0.0, 500.0, true, "m",
     "lanes this close to the ego's route go into the planner's map"},
    {"lateral-resolution", &SumoOptions::lateral_resolution, 0.0, 2.0, false, "m",
     "SUMO's sublane width (0: the lane-based model)"},
    {"driver-sigma", &SumoOptions::driver_sigma, 0.0, 1.0, false, "1",
     "the agents' driver imperfection (Krauss sigma)"},
    {"depart-timeout", &SumoOptions::depart_timeout, 0.0, 3600.0, false, "s",
     "how long the ego of a user network may take to depart"},
};

Status SumoOptions::validate() const {
  for (const SumoField& f : kSumoFields) {
    const double v = this->*f.member;
    const bool lo_ok = f.open_lo ? v > f.lo : v >= f.lo;
    if (!std::isfinite(v) || !lo_ok || v > f.hi) {
      return Status::format(StatusCode::kInvalidOption, "sumo.%s = %g: must be in %c%g, %g] %s",
                            f.name, v, f.open_lo ? '(' : '[', f.lo, f.hi, f.unit);
    }
  }
  if (lateral_resolution > 0.0 && lateral_resolution < 0.1) {
    return Status::format(StatusCode::kInvalidOption,
                          "sumo.lateral-resolution = %g: must be 0 or at least 0.1 m",
                          lateral_resolution);
  }
  if (netconvert.empty()) return Status(StatusCode::kInvalidOption, "sumo.netconvert is empty");
  return Status::ok();
}

Attributes driver_type(double c, const AgentParams& p, double sigma) {
  c = std::clamp(std::isfinite(c) ? c : 0.5, 0.0, 1.0);
  const double u = 1.0 - c;                                       // how little the driver gives way
  const double action_step = (1.0 + std::round(4.0 * u)) / 10.0;  // s, whole steps
  return {
      {"length", fmt(p.length)},
      {"width", fmt(p.width)},
      {"maxSpeed", fmt(p.idm.desired_speed)},
      {"speedFactor", "1"},
      {"speedDev", "0"},
      {"accel", fmt(p.idm.max_accel)},
      {"tau", fmt(std::max(p.idm.time_headway, 0.1))},
      {"minGap", fmt(p.idm.min_gap)},
      {"sigma", fmt(sigma)},
      // What c changes: braking for others, reaction, and the lane-change and
      // junction models' willingness to give way.
      {"decel", fmt(2.0 + 2.5 * c)},
      {"emergencyDecel", fmt(4.0 + 5.0 * c)},
      {"apparentDecel", fmt(2.0 + 2.5 * c)},
      {"actionStepLength", fmt(action_step)},
      {"lcCooperative", fmt(c)},
      {"lcCooperativeSpeed", fmt(c)},
      {"lcAssertive", fmt(1.0 + 2.0 * u)},
      {"impatience", fmt(u)},
      {"jmIgnoreFoeProb", fmt(0.5 * u)},
      {"jmIgnoreFoeSpeed", "5"},
      {"jmIgnoreJunctionFoeProb", fmt(0.8 * u)},
      {"jmTimegapMinor", fmt(0.5 + 1.5 * c)},
  };
}

namespace {

struct NetXml {
  std::ostringstream nodes, edges, connections;
  std::vector<std::string> ego_edges, agent_edges;
  double upstream = 0.0;  // m the agents' lane is extended before its start
};

// The first point of a polyline moved back by d along its first segment:
// SUMO's lanes cannot be driven before their start, the own simulator's can.
Point2 extended_start(const std::vector<Point2>& pts, double d) {
  const double dx = pts[1].x - pts[0].x, dy = pts[1].y - pts[0].y;
  const double n = std::max(std::hypot(dx, dy), 1e-9);
  return {pts[0].x - d * dx / n, pts[0].y - d * dy / n};
}

std::string shape_of(const std::vector<Point2>& pts) {
  std::string s;
  for (const Point2& p : pts) {
    if (!s.empty()) s += ' ';
    s += fmt(p.x) + "," + fmt(p.y);
  }
  return s;
}

void node(NetXml& x, const char* id, Point2 p, const char* type = "priority") {
  x.nodes << "  <node id=\"" << id << "\" x=\"" << fmt(p.x) << "\" y=\"" << fmt(p.y) << "\" type=\""
          << type << "\"/>\n";
}

void edge(NetXml& x, const char* id, const char* from, const char* to, int lanes, int priority,
          double speed, double width, const std::vector<Point2>& shape, LaneType type) {
  x.edges << "  <edge id=\"" << id << "\" from=\"" << from << "\" to=\"" << to << "\" numLanes=\""
          << lanes << "\" priority=\"" << priority << "\" speed=\"" << fmt(speed) << "\" width=\""
          << fmt(width) << "\" spreadType=\"center\" shape=\"" << shape_of(shape) << "\">\n"
          << "    <param key=\"" << kLaneTypeParam << "\" value=\""
          << kLaneTypeNames[static_cast<int>(type)] << "\"/>\n  </edge>\n";
}

void connect(NetXml& x, const char* from, const char* to, int from_lane = 0, int to_lane = 0) {
  x.connections << "  <connection from=\"" << from << "\" to=\"" << to << "\" fromLane=\""
                << from_lane << "\" toLane=\"" << to_lane << "\"/>\n";
}

std::vector<Point2> offset_line(const Path& p, double d) {
  std::vector<Point2> out;
  for (const Point2& q : p.points()) {
    const Frenet f = p.project(q);
    out.push_back(p.to_world(f.s, d));
  }
  return out;
}

// Adjacent merge: one two-lane edge (lane 0 the target lane, lane 1 the
// ego's) with a lane drop at the end of the ego's lane: only lane 0 goes on.
void adjacent_net(const Scenario& sc, NetXml& x) {
  const SimLane& target = sc.road.lanes[0];
  const SimLane& own = sc.road.lanes[1];
  const double w = sc.config.geometry.lane_width;
  const Point2 a = extended_start(target.center.points(), x.upstream);
  const Point2 end_own = own.center.points().back();
  const double x_end = end_own.x;
  const Path upstream(std::vector<Point2>{a, {x_end, a.y}});
  node(x, "a", {a.x, a.y + 0.5 * w}, "dead_end");
  node(x, "b", {x_end, a.y + 0.5 * w});
  node(x, "c", target.center.points().back(), "dead_end");
  edge(x, "A", "a", "b", 2, 1, target.speed_limit, w, offset_line(upstream, 0.5 * w),
       LaneType::kMain);
  edge(x, "B", "b", "c", 1, 1, target.speed_limit, w, {{x_end, a.y}, target.center.points().back()},
       LaneType::kMain);
  connect(x, "A", "B", 0, 0);
  x.ego_edges = {"A", "B"};
  x.agent_edges = {"A", "B"};
}

// On-ramp: the ramp and the main lane upstream join at the merge point; the
// main lane has the priority.
void onramp_net(const Scenario& sc, NetXml& x) {
  const SimLane& main = sc.road.lanes[0];
  const SimLane& ramp = sc.road.lanes[1];
  const Point2 j = ramp.center.points().back();
  const Point2 m0 = extended_start(main.center.points(), x.upstream);
  node(x, "m0", m0, "dead_end");
  node(x, "J", j);
  node(x, "m1", main.center.points().back(), "dead_end");
  node(x, "r0", ramp.center.points().front(), "dead_end");
  edge(x, "MI", "m0", "J", 1, 2, main.speed_limit, main.width, {m0, j}, LaneType::kMain);
  edge(x, "R", "r0", "J", 1, 1, ramp.speed_limit, ramp.width, ramp.center.points(),
       LaneType::kRamp);
  edge(x, "MO", "J", "m1", 1, 2, main.speed_limit, main.width, {j, main.center.points().back()},
       LaneType::kMain);
  connect(x, "MI", "MO");
  connect(x, "R", "MO");
  x.ego_edges = {"R", "MO"};
  x.agent_edges = {"MI", "MO"};
}

// Left turn: a four-arm junction at the origin; the ego turns left from the
// south arm across the oncoming southbound lane (the north-south road has
// the priority; a left turn gives way to oncoming traffic).
void left_turn_net(const Scenario& sc, NetXml& x) {
  const auto& L = sc.road.lanes;  // 1 approach, 2 oncoming, 3 turn, 4 exit, 5 through, 6 east
  const double w = sc.config.geometry.lane_width;
  const double h = -L[0].center.points().back().y;  // half size of the junction box
  const Point2 s_in = L[0].center.points().front();
  const Point2 n_in = extended_start(L[1].center.points(), x.upstream);
  const Point2 s_out = L[1].center.points().back(), w_out = L[3].center.points().back();
  const Point2 n_out = L[4].center.points().back(), w_in = L[5].center.points().front();
  const Point2 e_out = L[5].center.points().back();
  node(x, "C", {0.0, 0.0});
  node(x, "s_in", s_in, "dead_end");
  node(x, "n_in", n_in, "dead_end");
  node(x, "s_out", s_out, "dead_end");
  node(x, "w_out", w_out, "dead_end");
  node(x, "n_out", n_out, "dead_end");
  node(x, "w_in", w_in, "dead_end");
  node(x, "e_out", e_out, "dead_end");
  edge(x, "SI", "s_in", "C", 1, 2, L[0].speed_limit, w, {s_in, {s_in.x, -h}}, LaneType::kMain);
  edge(x, "NI", "n_in", "C", 1, 2, L[1].speed_limit, w, {n_in, {n_in.x, h}}, LaneType::kOncoming);
  edge(x, "SO", "C", "s_out", 1, 2, L[1].speed_limit, w, {{s_out.x, -h}, s_out},
       LaneType::kOncoming);
  edge(x, "NO", "C", "n_out", 1, 2, L[4].speed_limit, w, {{n_out.x, h}, n_out}, LaneType::kMain);
  edge(x, "WO", "C", "w_out", 1, 1, L[3].speed_limit, w, {{-h, w_out.y}, w_out}, LaneType::kMain);
  edge(x, "WI", "w_in", "C", 1, 1, L[5].speed_limit, w, {w_in, {-h, w_in.y}}, LaneType::kMain);
  edge(x, "EO", "C", "e_out", 1, 1, L[5].speed_limit, w, {{h, e_out.y}, e_out}, LaneType::kMain);
  connect(x, "SI", "WO");
  connect(x, "SI", "NO");
  connect(x, "NI", "SO");
  connect(x, "WI", "EO");
  x.ego_edges = {"SI", "WO"};
  x.agent_edges = {"NI", "SO"};
}

Status write_file(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
  f.close();
  if (!f) return Status::format(StatusCode::kIoError, "sumo: cannot write %s", p.c_str());
  return Status::ok();
}

std::string routes_xml(const Scenario& sc, const NetXml& x, double sigma) {
  std::ostringstream r;
  r << "<routes>\n";
  const VehicleParams& vp = sc.vehicle;
  r << "  <vType id=\"ego\" vClass=\"passenger\" length=\"" << fmt(vp.length) << "\" width=\""
    << fmt(vp.width) << "\" maxSpeed=\"40\" accel=\"4\" decel=\"8\" emergencyDecel=\"9\" "
    << "sigma=\"0\" minGap=\"0\" color=\"1,0,0\"/>\n";
  for (const AgentSpec& a : sc.agents) {
    r << "  <vType id=\"driver" << a.id << "\" vClass=\"passenger\"";
    for (const auto& [k, v] : driver_type(a.params.cooperativeness, a.params, sigma)) {
      r << " " << k << "=\"" << v << "\"";
    }
    r << "/>\n";
  }
  r << "  <route id=\"ego_route\" edges=\"";
  for (std::size_t i = 0; i < x.ego_edges.size(); ++i) r << (i ? " " : "") << x.ego_edges[i];
  r << "\"/>\n</routes>\n";
  return r.str();
}

}  // namespace

Status make_work_dir(const SumoOptions& options, std::string* dir) {
  std::error_code ec;
  if (!options.work_dir.empty()) {
    fs::create_directories(options.work_dir, ec);
    if (ec) {
      return Status::format(StatusCode::kIoError, "sumo: cannot create the work folder %s: %s",
                            options.work_dir.c_str(), ec.message().c_str());
    }
    *dir = options.work_dir;
    return Status::ok();
  }
  std::string templ = (fs::temp_directory_path(ec) / "aimppi-sumo-XXXXXX").string();
  if (mkdtemp(templ.data()) == nullptr) {
    return Status::format(StatusCode::kIoError, "sumo: cannot create a work folder in %s: %s",
                          fs::temp_directory_path(ec).c_str(), std::strerror(errno));
  }
  *dir = templ;
  return Status::ok();
}

Status run_program(const std::vector<std::string>& argv, const std::string& log_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    return Status::format(StatusCode::kIoError,
                          "sumo: cannot run %s: %s (is SUMO installed? scripts/setup.sh "
                          "--with-sumo)",
                          argv[0].c_str(), std::strerror(rc));
  }
  int wstatus = 0;
  pid_t w = 0;
  while ((w = waitpid(pid, &wstatus, 0)) < 0 && errno == EINTR) {
  }
  if (w < 0) {
    return Status::format(StatusCode::kIoError, "sumo: waiting for %s: %s", argv[0].c_str(),
                          std::strerror(errno));
  }
  if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0) {
    return Status::format(StatusCode::kIoError, "sumo: %s failed: %s (log: %s)", argv[0].c_str(),
                          last_error_line(log_path).c_str(), log_path.c_str());
  }
  return Status::ok();
}

Status write_scenario_network(const Scenario& sc, const SumoOptions& options, NetworkFiles* out) {
  if (Status s = options.validate(); !s) return s;
  NetXml x;
  for (const AgentSpec& a : sc.agents) {
    x.upstream = std::max(x.upstream, -(a.s0 - 0.5 * a.params.length));
  }
  if (x.upstream > 0.0) x.upstream += 20.0;
  x.nodes << "<nodes>\n";
  x.edges << "<edges>\n";
  x.connections << "<connections>\n";
  const std::size_t need = sc.config.kind == ScenarioKind::kLeftTurn ? 6 : 2;
  if (sc.road.lanes.size() < need) {
    return Status::format(StatusCode::kInvalidInput, "sumo: scenario %s has %zu lanes, needs %zu",
                          std::string(to_string(sc.config.kind)).c_str(), sc.road.lanes.size(),
                          need);
  }
  switch (sc.config.kind) {
    case ScenarioKind::kAdjacentMerge:
      adjacent_net(sc, x);
      break;
    case ScenarioKind::kOnrampMerge:
      onramp_net(sc, x);
      break;
    case ScenarioKind::kLeftTurn:
      left_turn_net(sc, x);
      break;
  }
  x.nodes << "</nodes>\n";
  x.edges << "</edges>\n";
  x.connections << "</connections>\n";
  NetworkFiles f;
  if (Status s = make_work_dir(options, &f.dir); !s) return s;
  const fs::path dir(f.dir);
  for (const auto& [name, text] :
       {std::pair{"net.nod.xml", x.nodes.str()}, std::pair{"net.edg.xml", x.edges.str()},
        std::pair{"net.con.xml", x.connections.str()},
        std::pair{"routes.rou.xml", routes_xml(sc, x, options.driver_sigma)}}) {
    if (Status s = write_file(dir / name, text); !s) return s;
  }
  f.net = (dir / "net.net.xml").string();
  f.routes = (dir / "routes.rou.xml").string();
  const std::string log = (dir / "netconvert.log").string();
  std::remove(log.c_str());
  const std::vector<std::string> argv = {
      options.netconvert, "--node-files", (dir / "net.nod.xml").string(), "--edge-files",
      (dir / "net.edg.xml").string(), "--connection-files", (dir / "net.con.xml").string(),
      "--output-file", f.net, "--offset.disable-normalization", "true", "--no-turnarounds", "true",
      // Junctions no larger than the lanes need: a
      // lane drop keeps its lane to its end.
      "--default.junctions.radius", "0.5", "--xml-validation", "never", "--no-warnings", "true"};
  if (Status s = run_program(argv, log); !s) return s;
  f.ego_edges = x.ego_edges;
  f.agent_edges = x.agent_edges;
  *out = std::move(f);
  return Status::ok();
}

}  // namespace aimppi::sim::sumo
