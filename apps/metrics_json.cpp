#include "metrics_json.hpp"

#include <cmath>
#include <string>

namespace aimppi::cli {

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json metrics_json(const sim::Metrics& m) {
  return {
      {"mean_velocity", m.mean_velocity},
      {"task_done", m.task_done},
      {"task_time", number_or_null(m.task_time)},
      {"gap_after_merge", number_or_null(m.gap_after_merge)},
      {"target_vehicle", m.target_vehicle},
      {"collision", m.collision},
      {"collision_time", number_or_null(m.collision_time)},
      {"collided_with", m.collision ? nlohmann::json(m.collided_with) : nlohmann::json(nullptr)},
      {"deadlock", m.deadlock},
      {"deadlock_reason", std::string(sim::to_string(m.deadlock_reason))},
      {"max_stopped_time", m.max_stopped_time},
      {"travelled_distance", m.travelled_distance},
      {"duration", m.duration},
      {"entry_time", number_or_null(m.entry_time)},
      {"contested_agent", m.contested_agent},
      {"contested_coop", number_or_null(m.contested_coop)},
      {"termination", std::string(sim::to_string(m.termination))}};
}

}  // namespace aimppi::cli
