// The libsumo calls of the bridge, each behind a catch.
#include "sim/sumo/sumo_session.hpp"

#include <libsumo/libsumo.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

namespace aimppi::sim::sumo {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

// SUMO's angle: degrees, clockwise from north; ours: radians from +x.
double heading_of(double sumo_angle) {
  return (90.0 - sumo_angle) * kPi / 180.0;
}
double sumo_angle_of(double heading) {
  return 90.0 - heading * 180.0 / kPi;
}

Status sumo_error(const char* what, const std::string& log, const std::exception* e) {
  std::string msg = e != nullptr ? e->what() : "unknown error";
  // libsumo reports a failed start as "Process Error" (or a summary); the
  // reason is SUMO's error line, in its log or, before the log was open, in
  // what it printed (sumo.out beside it).
  std::string reason = last_error_line(log, true);
  if (reason.empty()) {
    reason = last_error_line((fs::path(log).parent_path() / "sumo.out").string(), true);
  }
  if (msg.empty() || msg == "Process Error") {
    msg = reason.empty() ? "no message (see SUMO's log)" : reason;
  } else if (!reason.empty() && reason.find(msg) == std::string::npos) {
    msg += " (" + reason + ")";
  }
  return Status::format(StatusCode::kInvalidInput, "sumo: %s: %s", what, msg.c_str());
}

template <typename F>
Status guarded(const char* what, const std::string& log, F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return sumo_error(what, log, &e);
  } catch (...) {
    return sumo_error(what, log, nullptr);
  }
  return Status::ok();
}

std::vector<Point2> points_of(const libsumo::TraCIPositionVector& v) {
  std::vector<Point2> out;
  for (const auto& p : v.value) out.push_back({p.x, p.y});
  return out;
}

void append_unique(std::vector<Point2>& a, const std::vector<Point2>& b) {
  for (const Point2& p : b) {
    if (!a.empty() && std::hypot(p.x - a.back().x, p.y - a.back().y) < 0.1) continue;
    a.push_back(p);
  }
}

bool is_internal(const std::string& lane) {
  return !lane.empty() && lane[0] == ':';
}

LaneType parse_type(const std::string& name) {
  for (int t = 0; t < 4; ++t) {
    if (name == kLaneTypeNames[t]) return static_cast<LaneType>(t);
  }
  return LaneType::kMain;
}

}  // namespace

Session::~Session() {
  close();
}

Status Session::start(const std::string& net, const std::string& routes, const SumoOptions& options,
                      std::uint64_t seed, const std::string& dir) {
  close();
  log_ = (fs::path(dir) / "sumo.log").string();
  out_ = (fs::path(dir) / "sumo.out").string();
  std::remove(log_.c_str());
  std::remove(out_.c_str());
  // Files SUMO cannot open would only give "Process Error" (and a message on
  // stderr before its log is open): name them here. Route files are a
  // comma-separated list.
  std::vector<std::pair<std::string, const char*>> files = {{net, "the network"}};
  for (std::size_t a = 0; !routes.empty() && a <= routes.size();) {
    const std::size_t b = std::min(routes.find(',', a), routes.size());
    if (b > a) files.push_back({routes.substr(a, b - a), "the route file"});
    a = b + 1;
  }
  for (const auto& [file, what] : files) {
    if (!std::ifstream(file)) {
      return Status::format(StatusCode::kIoError, "sumo: cannot read %s '%s'", what, file.c_str());
    }
  }
  std::vector<std::string> args = {"sumo",
                                   "--net-file",
                                   net,
                                   "--step-length",
                                   "0.1",
                                   "--no-step-log",
                                   "true",
                                   "--xml-validation",
                                   "never",
                                   "--collision.action",
                                   "warn",
                                   "--collision.mingap-factor",
                                   "0",
                                   "--collision.check-junctions",
                                   "true",
                                   "--time-to-teleport",
                                   "-1",
                                   "--seed",
                                   std::to_string(seed % 2147483647u),
                                   "--log",
                                   log_};
  if (!routes.empty()) args.insert(args.end(), {"--route-files", routes});
  if (options.lateral_resolution > 0.0) {
    args.insert(args.end(), {"--lateral-resolution", fmt(options.lateral_resolution)});
  }
  args.insert(args.end(), options.extra_args.begin(), options.extra_args.end());
  // SUMO's --log has its own file offset: what it prints goes to another file.
  quiet_ = std::make_unique<OutputToFile>(out_);
  Status s = guarded("could not start", log_, [&] { libsumo::Simulation::start(args); });
  if (!s) {
    quiet_.reset();
    return s;
  }
  running_ = true;
  return Status::ok();
}

void Session::close() {
  if (running_) {
    try {
      libsumo::Simulation::close();
    } catch (...) {
      // Already gone (SUMO ended it): nothing left to close.
    }
    running_ = false;
  }
  quiet_.reset();
}

Status Session::step(std::vector<std::pair<std::string, std::string>>* collisions) {
  collisions->clear();
  return guarded("the simulation step failed", log_, [&] {
    libsumo::Simulation::step();
    for (const auto& c : libsumo::Simulation::getCollisions()) {
      // SUMO may report a pair more than once (lane and junction checks).
      const std::pair<std::string, std::string> p{c.collider, c.victim};
      if (std::find(collisions->begin(), collisions->end(), p) == collisions->end()) {
        collisions->push_back(p);
      }
    }
  });
}

double Session::time() const {
  try {
    return libsumo::Simulation::getTime();
  } catch (...) {
    return std::nan("");
  }
}

Status Session::add_vehicle(const std::string& id, const std::string& type,
                            const std::vector<std::string>& chain, Point2 front) {
  return guarded(("adding vehicle '" + id + "'").c_str(), log_, [&] {
    const auto rp = libsumo::Simulation::convertRoad(front.x, front.y, false, "passenger");
    auto it = std::find(chain.begin(), chain.end(), rp.edgeID);
    if (it == chain.end()) {
      throw std::runtime_error("its start (" + fmt(front.x) + ", " + fmt(front.y) + ") maps to '" +
                               rp.edgeID + "', not onto its route");
    }
    const std::string route = "route_" + id;
    libsumo::Route::add(route, std::vector<std::string>(it, chain.end()));
    // Inserted standing (always safe: SUMO would hold back a vehicle whose
    // speed its own model finds unsafe); set_speed() gives it its speed once in.
    libsumo::Vehicle::add(id, route, type, "now", std::to_string(rp.laneIndex), fmt(rp.pos), "0");
  });
}

Status Session::set_speed(const std::string& id, double speed) {
  return guarded(("setting the speed of '" + id + "'").c_str(), log_,
                 [&] { libsumo::Vehicle::setPreviousSpeed(id, std::max(speed, 0.0)); });
}

bool Session::has_vehicle(const std::string& id) const {
  try {
    const auto ids = libsumo::Vehicle::getIDList();
    return std::find(ids.begin(), ids.end(), id) != ids.end();
  } catch (...) {
    return false;
  }
}

Status Session::read_vehicles(const std::string& skip, std::vector<VehicleState>* out) const {
  out->clear();
  return guarded("reading the vehicles", log_, [&] {
    for (const std::string& id : libsumo::Vehicle::getIDList()) {
      if (id == skip) continue;
      VehicleState v;
      v.id = id;
      const auto p = libsumo::Vehicle::getPosition(id);  // front bumper centre
      const double h = heading_of(libsumo::Vehicle::getAngle(id));
      v.length = libsumo::Vehicle::getLength(id);
      v.width = libsumo::Vehicle::getWidth(id);
      v.pose = AgentPose{p.x - 0.5 * v.length * std::cos(h), p.y - 0.5 * v.length * std::sin(h),
                         std::atan2(std::sin(h), std::cos(h)), libsumo::Vehicle::getSpeed(id)};
      out->push_back(v);
    }
  });
}

Status Session::vehicle_state(const std::string& id, const VehicleParams& vp, EgoState* out) const {
  return guarded(("reading vehicle '" + id + "'").c_str(), log_, [&] {
    const auto p = libsumo::Vehicle::getPosition(id);
    const double h = heading_of(libsumo::Vehicle::getAngle(id));
    const double back = vp.length - vp.rear_overhang;  // front bumper to rear axle
    *out = EgoState{p.x - back * std::cos(h), p.y - back * std::sin(h),
                    std::atan2(std::sin(h), std::cos(h)), libsumo::Vehicle::getSpeed(id), 0.0};
  });
}

Status Session::vehicle_size(const std::string& id, double* length, double* width) const {
  return guarded(("reading vehicle '" + id + "'").c_str(), log_, [&] {
    *length = libsumo::Vehicle::getLength(id);
    *width = libsumo::Vehicle::getWidth(id);
  });
}

Status Session::take_over(const std::string& id) {
  return guarded(("taking over vehicle '" + id + "'").c_str(), log_,
                 [&] { libsumo::Vehicle::setLaneChangeMode(id, 0); });
}

Status Session::move(const std::string& id, const VehicleParams& vp, const EgoState& s) {
  return guarded(("moving vehicle '" + id + "'").c_str(), log_, [&] {
    const double front = vp.length - vp.rear_overhang;
    libsumo::Vehicle::moveToXY(id, "", -1, s.x + front * std::cos(s.heading),
                               s.y + front * std::sin(s.heading), sumo_angle_of(s.heading), 1);
  });
}

Status Session::route_path(const std::string& id, Path* out) const {
  return guarded(("reading the route of '" + id + "'").c_str(), log_, [&] {
    const std::vector<std::string> edges = libsumo::Vehicle::getRoute(id);
    int lane_index = libsumo::Vehicle::getLaneIndex(id);
    std::vector<Point2> pts;
    for (std::size_t e = 0; e < edges.size(); ++e) {
      const int lanes = libsumo::Edge::getLaneNumber(edges[e]);
      lane_index = std::clamp(lane_index, 0, std::max(lanes - 1, 0));
      std::string lane = edges[e] + "_" + std::to_string(lane_index);
      std::string via, next;
      if (e + 1 < edges.size()) {
        // The lane of this edge that leads on, nearest the current one.
        int best = 1 << 30;
        for (int l = 0; l < lanes; ++l) {
          const std::string cand = edges[e] + "_" + std::to_string(l);
          for (const auto& c : libsumo::Lane::getLinks(cand)) {
            if (libsumo::Lane::getEdgeID(c.approachedLane) != edges[e + 1]) continue;
            if (std::abs(l - lane_index) < best) {
              best = std::abs(l - lane_index);
              lane = cand, via = c.approachedInternal, next = c.approachedLane;
            }
          }
        }
      }
      append_unique(pts, points_of(libsumo::Lane::getShape(lane)));
      // Internal lanes may come in pieces (an internal junction, where a
      // turn waits): each piece's link to the next lane names the next piece
      // as its approachedInternal.
      for (int guard = 0; !via.empty() && is_internal(via) && guard < 8; ++guard) {
        append_unique(pts, points_of(libsumo::Lane::getShape(via)));
        std::string piece;
        for (const auto& c : libsumo::Lane::getLinks(via)) {
          if (c.approachedLane == next) piece = c.approachedInternal;
        }
        via = piece;
      }
      if (!next.empty()) lane_index = std::stoi(next.substr(next.rfind('_') + 1));
    }
    *out = Path(std::move(pts));
  });
}

Status Session::lane_map(const Path& route, double range, Map* out,
                         std::vector<std::string>* names) const {
  out->lanes.clear();
  names->clear();
  return guarded("reading the lanes", log_, [&] {
    const auto near_route = [&](const std::vector<Point2>& shape) {
      const Path p(shape);
      const double len = p.length();
      for (double s = 0.0; s <= len + 1e-9; s += std::max(std::min(5.0, len), 0.5)) {
        const Frenet f = route.project(p.point_at(s));
        if (std::abs(f.d) <= range && f.s >= -range && f.s <= route.length() + range) return true;
      }
      return false;
    };
    std::map<std::string, int> index;
    std::map<std::string, LaneType> internal_type;
    std::vector<std::vector<libsumo::TraCIConnection>> links;
    for (const std::string& id : libsumo::Lane::getIDList()) {
      std::vector<Point2> shape = points_of(libsumo::Lane::getShape(id));
      if (shape.size() < 2 || !near_route(shape)) continue;
      // Only lanes a car may drive (not sidewalks, crossings, walking areas).
      const auto allowed = libsumo::Lane::getAllowed(id);
      if (!allowed.empty() &&
          std::find(allowed.begin(), allowed.end(), "passenger") == allowed.end()) {
        continue;
      }
      Lane l;
      l.id = static_cast<std::int32_t>(out->lanes.size()) + 1;
      l.width = libsumo::Lane::getWidth(id);
      l.speed_limit = libsumo::Lane::getMaxSpeed(id);
      l.centerline = std::move(shape);
      if (!is_internal(id)) {
        l.type =
            parse_type(libsumo::Edge::getParameter(libsumo::Lane::getEdgeID(id), kLaneTypeParam));
      }
      index[id] = l.id;
      names->push_back(id);
      links.push_back(libsumo::Lane::getLinks(id));
      // An internal lane that turns is a turn lane; one that goes straight
      // on has the type of the lane it comes from.
      for (const auto& c : links.back()) {
        if (c.approachedInternal.empty()) continue;
        const bool turns = c.direction != "s";
        internal_type[c.approachedInternal] = turns ? LaneType::kTurn : l.type;
      }
      out->lanes.push_back(std::move(l));
    }
    for (std::size_t i = 0; i < out->lanes.size(); ++i) {
      Lane& l = out->lanes[i];
      if (auto it = internal_type.find((*names)[i]); it != internal_type.end()) l.type = it->second;
      for (const auto& c : links[i]) {
        // Into the connection's internal lane, or past it when that is not mapped.
        auto it = index.find(c.approachedInternal);
        if (it == index.end()) it = index.find(c.approachedLane);
        if (it != index.end()) l.successors.push_back(it->second);
      }
    }
  });
}

}  // namespace aimppi::sim::sumo
