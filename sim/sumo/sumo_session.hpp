// One running libsumo simulation: start and close, the vehicles, the lane
// map and the ego's route read from the network, the ego moved. Every
// libsumo call is caught: failures come back as a Status naming the call.
// Thread-safety: one Session per process at a time (libsumo's limit).
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "aimppi/dynamics.hpp"
#include "aimppi/sim/geometry.hpp"
#include "aimppi/sim/sumo.hpp"
#include "sim/sumo/sumo_util.hpp"

namespace aimppi::sim::sumo {

struct VehicleState {
  std::string id;
  AgentPose pose;  // box centre, heading (rad, from +x), speed
  double length = 0.0, width = 0.0;
};

class Session {
 public:
  Session() = default;
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Starts SUMO on the files (0.1 s step, collisions checked and kept,
  // no teleports, SUMO's log in dir/sumo.log, what it prints in dir/sumo.out).
  Status start(const std::string& net, const std::string& routes, const SumoOptions& options,
               std::uint64_t seed, const std::string& dir);
  void close();
  bool running() const { return running_; }
  const std::string& log_path() const { return log_; }

  // One simulation step; the collisions SUMO saw in it (collider, victim).
  Status step(std::vector<std::pair<std::string, std::string>>* collisions);
  double time() const;

  // Adds a vehicle of `type`, standing, with its front bumper at `front` on
  // the lane there, routed along the rest of `chain` from that lane's edge;
  // it is in the simulation after the next step.
  Status add_vehicle(const std::string& id, const std::string& type,
                     const std::vector<std::string>& chain, Point2 front);
  // Its speed now (SUMO's "previous speed": what its next step starts from).
  Status set_speed(const std::string& id, double speed);
  bool has_vehicle(const std::string& id) const;
  // Every vehicle but `skip`.
  Status read_vehicles(const std::string& skip, std::vector<VehicleState>* out) const;
  // The vehicle's state as the rear axle of a bicycle of geometry `vp`.
  Status vehicle_state(const std::string& id, const VehicleParams& vp, EgoState* out) const;
  Status vehicle_size(const std::string& id, double* length, double* width) const;
  // Takes the vehicle out of SUMO's control (no lane changes of its own).
  Status take_over(const std::string& id);
  // Moves it to the bicycle state (moveToXY, keepRoute 1: onto its route).
  Status move(const std::string& id, const VehicleParams& vp, const EgoState& s);

  // The vehicle's route as one polyline through the lanes that connect.
  Status route_path(const std::string& id, Path* out) const;
  // The lanes within `range` of the route (ids 1.. in out->lanes order).
  Status lane_map(const Path& route, double range, Map* out, std::vector<std::string>* names) const;

 private:
  bool running_ = false;
  std::string log_, out_;  // SUMO's --log, and what it prints (stdout, stderr)
  std::unique_ptr<OutputToFile> quiet_;
};

}  // namespace aimppi::sim::sumo
