// The JSON form of a planner Scene (with its map), for `aimppi plan --scene`
// and the Python module's Scene.to_json / Scene.from_json:
//   {"time": s, "ego": [x, y, heading, speed, steering], "ego_history": [[...5], ...],
//    "route": {"path": [[x, y], ...], "target_speed": m/s},
//    "agents": [{"id", "type": "vehicle|cyclist|pedestrian|static", "length", "width",
//                "history": [[x, y, heading, speed], ...]}],
//    "lanes": [{"id", "type": "main|ramp|turn|oncoming", "width", "speed_limit",
//               "centerline": [[x, y], ...], "successors": [id, ...]}]}
// Numbers are written to round-trip exactly; NaN and infinities as null,
// which reads back as NaN (the planner then flags the scene as bad input).
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <string_view>

#include "aimppi/status.hpp"
#include "aimppi/types.hpp"

namespace aimppi::cli {

std::string scene_to_json(const Scene& scene);

// Reads the JSON form into *scene and *map (scene->map = map when it has
// lanes, else null); a named error for malformed text or a wrong shape.
Status scene_from_json(std::string_view text, Scene* scene, Map* map);

}  // namespace aimppi::cli
