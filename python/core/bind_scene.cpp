// aimppi.Scene: a planner scene from numpy arrays. Shapes and dtypes are
// checked here (ValueError / TypeError naming the argument); values are not:
// NaN or infinite states reach the planner, which returns its flagged
// fallback plan, as in C++.
#include <climits>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "aimppi/time_grid.hpp"
#include "core.hpp"
#include "scene_json.hpp"

namespace aimppi::py_core {

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// A sequence as a list; TypeError naming `what` for anything else.
py::list as_list(const py::handle& obj, const std::string& what) {
  if (py::isinstance<py::str>(obj) || !py::isinstance<py::iterable>(obj)) {
    throw py::type_error(what + " must be a sequence, got " +
                         std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  return py::list(py::reinterpret_borrow<py::object>(obj));
}

// A real-valued array (float, int or unsigned) as doubles; TypeError otherwise.
Array real_array(const py::handle& obj, const char* what) {
  const py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error(std::string(what) + " must be array-like");
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(std::string(what) + " must hold real numbers, got dtype " +
                         std::string(py::str(a.dtype())));
  }
  return Array::ensure(a);
}

// Checks a's dimensions: -1 = any size; `min_last` > 0: the last at least that.
void need_shape(const Array& a, std::vector<py::ssize_t> dims, const char* what, const char* want,
                py::ssize_t min_last = 0) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(dims.size());
  for (std::size_t i = 0; ok && i < dims.size(); ++i) {
    if (dims[i] >= 0 && a.shape(static_cast<py::ssize_t>(i)) != dims[i]) ok = false;
  }
  if (ok && min_last > 0 && a.shape(a.ndim() - 1) < min_last) ok = false;
  if (!ok) {
    throw py::value_error(std::string(what) + ": expected shape " + want + ", got " +
                          shape_text(a));
  }
}

EgoState ego_row(const double* p, py::ssize_t n) {
  return {p[0], p[1], p[2], p[3], n > 4 ? p[4] : 0.0};
}

EgoState read_ego(const py::handle& obj) {
  const Array a = real_array(obj, "ego");
  if (a.ndim() != 1 || (a.shape(0) != 4 && a.shape(0) != 5)) {
    throw py::value_error(
        "ego: expected shape (4,) or (5,) [x, y, heading, speed(, steering)], got " +
        shape_text(a));
  }
  return ego_row(a.data(), a.shape(0));
}

std::vector<Point2> read_points(const py::handle& obj, const std::string& what) {
  const Array a = real_array(obj, what.c_str());
  need_shape(a, {-1, 2}, what.c_str(), "(n, 2)");
  std::vector<Point2> out(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out[i] = {a.at(i, 0), a.at(i, 1)};
  return out;
}

// Per-item values: a scalar for all, or a sequence of `n`.
std::vector<double> per_item(const py::object& obj, std::size_t n, double fallback,
                             const char* what) {
  if (obj.is_none()) return std::vector<double>(n, fallback);
  const Array a = real_array(obj, what);
  if (a.ndim() == 0) return std::vector<double>(n, *a.data());
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n) {
    throw py::value_error(std::string(what) + ": expected a number or shape (" + std::to_string(n) +
                          ",), got " + shape_text(a));
  }
  return std::vector<double>(a.data(), a.data() + n);
}

// One id per item (int32 integers), or 0-based / 1-based counting when absent.
std::vector<std::int32_t> read_ids(const py::object& obj, std::size_t n, int first,
                                   const char* what) {
  std::vector<std::int32_t> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<std::int32_t>(first + i);
  if (obj.is_none()) return ids;
  const py::list list = as_list(obj, what);
  if (list.size() != n) {
    throw py::value_error(std::string(what) + ": expected " + std::to_string(n) + " ids, got " +
                          std::to_string(list.size()));
  }
  for (std::size_t i = 0; i < n; ++i) {
    long long v = 0;
    if (!is_py_integer(list[i]) || !py_integer_in(list[i], INT32_MIN, INT32_MAX, &v)) {
      throw py::value_error(std::string(what) + "[" + std::to_string(i) + "] = " +
                            py_repr(list[i]) + ": must be an integer in [-2^31, 2^31 - 1]");
    }
    ids[i] = static_cast<std::int32_t>(v);
  }
  return ids;
}

template <std::size_t N>
int read_kind(const py::handle& v, const char* const (&names)[N], const std::string& what) {
  if (py::isinstance<py::str>(v)) {
    const std::string s = v.cast<std::string>();
    for (std::size_t i = 0; i < N; ++i) {
      if (s == names[i]) return static_cast<int>(i);
    }
  } else if (long long i = 0; is_py_integer(v) && py_integer_in(v, 0, N - 1, &i)) {
    return static_cast<int>(i);
  }
  std::string list;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) list += ", ";
    list += names[i];
  }
  throw py::value_error(what + ": must be one of " + list + " (or its index)");
}

const auto& kAgentTypes = kAgentTypeNames;
const auto& kLaneTypes = kLaneTypeNames;

void read_agents(SceneHolder& h, const py::object& agents, const py::object& ids,
                 const py::object& sizes, const py::object& types) {
  if (agents.is_none()) return;
  const Array a = real_array(agents, "agents");
  need_shape(a, {-1, -1, -1}, "agents", "(agents, history, 3+) [x, y, heading(, speed)]", 3);
  const py::ssize_t n = a.shape(0), hist = a.shape(1), cols = a.shape(2);
  if (n > 0 && hist < 1) throw py::value_error("agents: the history needs at least one pose");
  const std::vector<std::int32_t> id_v = read_ids(ids, static_cast<std::size_t>(n), 1, "agent_ids");
  std::vector<double> length(static_cast<std::size_t>(n), 4.8), width(length.size(), 2.0);
  if (!sizes.is_none()) {
    const Array s = real_array(sizes, "agent_sizes");
    need_shape(s, {n, 2}, "agent_sizes", "(agents, 2) [length, width]");
    for (py::ssize_t i = 0; i < n; ++i) length[i] = s.at(i, 0), width[i] = s.at(i, 1);
  }
  py::list type_list;
  if (!types.is_none()) {
    type_list = as_list(types, "agent_types");
    if (static_cast<py::ssize_t>(type_list.size()) != n) {
      throw py::value_error("agent_types: expected " + std::to_string(n) + " entries, got " +
                            std::to_string(type_list.size()));
    }
  }
  for (py::ssize_t i = 0; i < n; ++i) {
    AgentTrack t;
    t.id = id_v[i];
    t.length = length[i];
    t.width = width[i];
    if (!types.is_none()) {
      t.type = static_cast<AgentType>(
          read_kind(type_list[i], kAgentTypes, "agent_types[" + std::to_string(i) + "]"));
    }
    for (py::ssize_t k = 0; k < hist; ++k) {
      AgentPose p{a.at(i, k, 0), a.at(i, k, 1), a.at(i, k, 2), 0.0};
      if (cols > 3) {
        p.speed = a.at(i, k, 3);
      } else if (hist > 1) {
        // No speed column: the speed between this pose and its neighbour.
        const py::ssize_t j0 = k > 0 ? k - 1 : 0, j1 = k > 0 ? k : 1;
        p.speed = std::hypot(a.at(i, j1, 0) - a.at(i, j0, 0), a.at(i, j1, 1) - a.at(i, j0, 1)) /
                  kPredictorDt;
      }
      t.history.push_back(p);
    }
    h.scene.agents.push_back(std::move(t));
  }
}

void read_lanes(SceneHolder& h, const py::object& lanes, const py::object& widths,
                const py::object& ids, const py::object& successors, const py::object& types,
                const py::object& limits) {
  if (lanes.is_none()) return;
  const py::list list = as_list(lanes, "lanes");
  const std::size_t n = list.size();
  const std::vector<double> w = per_item(widths, n, 3.5, "lane_widths");
  const std::vector<double> v = per_item(limits, n, 13.9, "lane_speed_limits");
  const std::vector<std::int32_t> id_v = read_ids(ids, n, 0, "lane_ids");
  py::list succ, kinds;
  if (!successors.is_none()) {
    succ = as_list(successors, "lane_successors");
    if (succ.size() != n) throw py::value_error("lane_successors: expected one list per lane");
  }
  if (!types.is_none()) {
    kinds = as_list(types, "lane_types");
    if (kinds.size() != n) throw py::value_error("lane_types: expected one entry per lane");
  }
  for (std::size_t i = 0; i < n; ++i) {
    Lane lane;
    lane.id = id_v[i];
    lane.width = w[i];
    lane.speed_limit = v[i];
    lane.centerline = read_points(list[i], "lanes[" + std::to_string(i) + "]");
    if (!successors.is_none()) {
      const std::string what = "lane_successors[" + std::to_string(i) + "]";
      for (std::int32_t id : read_ids(succ[i], py::len(as_list(succ[i], what)), 0, what.c_str())) {
        lane.successors.push_back(id);
      }
    }
    if (!types.is_none()) {
      lane.type = static_cast<LaneType>(
          read_kind(kinds[i], kLaneTypes, "lane_types[" + std::to_string(i) + "]"));
    }
    h.map->lanes.push_back(std::move(lane));
  }
}

// A number argument (int, float or a numpy scalar of one; not a bool).
double read_number(const py::object& v, const char* what) {
  if (!is_py_real(v)) {
    throw py::type_error(std::string(what) + " must be a number, got " +
                         std::string(py::str(py::type::of(v).attr("__name__"))));
  }
  const double x = PyFloat_AsDouble(v.ptr());
  if (PyErr_Occurred()) {
    PyErr_Clear();
    throw py::value_error(std::string(what) + " = " + py_repr(v) + ": too large for a float");
  }
  return x;
}

SceneHolder make_scene(const py::object& ego, const py::object& route,
                       const py::object& target_speed, const py::object& time,
                       const py::object& ego_history, const py::object& agents,
                       const py::object& agent_ids, const py::object& agent_sizes,
                       const py::object& agent_types, const py::object& lanes,
                       const py::object& lane_widths, const py::object& lane_ids,
                       const py::object& lane_successors, const py::object& lane_types,
                       const py::object& lane_speed_limits) {
  SceneHolder h;
  h.scene.time = read_number(time, "time");
  h.scene.ego = read_ego(ego);
  h.scene.route.path = read_points(route, "route");
  h.scene.route.target_speed = read_number(target_speed, "target_speed");
  if (!ego_history.is_none()) {
    const Array a = real_array(ego_history, "ego_history");
    if (a.ndim() != 2 || (a.shape(1) != 4 && a.shape(1) != 5)) {
      throw py::value_error("ego_history: expected shape (history, 4) or (history, 5), got " +
                            shape_text(a));
    }
    for (py::ssize_t k = 0; k < a.shape(0); ++k) {
      h.scene.ego_history.push_back(ego_row(a.data(k, 0), a.shape(1)));
    }
  }
  read_agents(h, agents, agent_ids, agent_sizes, agent_types);
  read_lanes(h, lanes, lane_widths, lane_ids, lane_successors, lane_types, lane_speed_limits);
  h.scene.map = h.map->lanes.empty() ? nullptr : h.map.get();
  return h;
}

py::array_t<double> ego_array(const EgoState& e) {
  py::array_t<double> a(5);
  double* p = a.mutable_data();
  p[0] = e.x, p[1] = e.y, p[2] = e.heading, p[3] = e.speed, p[4] = e.steering;
  return a;
}

}  // namespace

void bind_scene(py::module_& m) {
  py::class_<SceneHolder>(m, "Scene", R"(A planning scene (SI units, radians, a fixed world frame).

ego: (5,) or (4,) [x m, y m, heading rad, speed m/s(, steering rad)], the
  measured rear-axle state. route: (n, 2) the path to track, m.
target_speed: m/s (default 10). time: s, monotonic (default 0).
ego_history: (H, 4|5) past ego states at 0.1 s, oldest first (optional).
agents: (N, H, 3+) tracks at 0.1 s, oldest first, the last row now:
  x, y, heading(, speed); without the speed column it is taken from the
  positions. agent_ids (N,) ints (default 1..N), agent_sizes (N, 2)
  [length, width] m (default 4.8 x 2.0), agent_types: 'vehicle',
  'cyclist', 'pedestrian' or 'static' per agent (default vehicle).
lanes: list of (n, 2) centrelines, m; lane_widths and lane_speed_limits a
  number or one per lane (default 3.5 m, 13.9 m/s), lane_ids (default
  0..L-1), lane_successors a list of id lists, lane_types 'main', 'ramp',
  'turn' or 'oncoming' per lane.
Wrong shapes or dtypes raise ValueError / TypeError; NaN values are passed
on and get the planner's flagged fallback plan.)")
      .def(py::init(&make_scene), py::arg("ego"), py::arg("route"), py::kw_only(),
           py::arg("target_speed") = py::float_(10.0), py::arg("time") = py::float_(0.0),
           py::arg("ego_history") = py::none(), py::arg("agents") = py::none(),
           py::arg("agent_ids") = py::none(), py::arg("agent_sizes") = py::none(),
           py::arg("agent_types") = py::none(), py::arg("lanes") = py::none(),
           py::arg("lane_widths") = py::none(), py::arg("lane_ids") = py::none(),
           py::arg("lane_successors") = py::none(), py::arg("lane_types") = py::none(),
           py::arg("lane_speed_limits") = py::none())
      .def_property_readonly(
          "ego", [](const SceneHolder& h) { return ego_array(h.scene.ego); },
          "(5,) the measured ego state")
      .def_property_readonly("agent_count",
                             [](const SceneHolder& h) { return h.scene.agents.size(); })
      .def_property_readonly("lane_count", [](const SceneHolder& h) { return h.map->lanes.size(); })
      .def_property_readonly("time", [](const SceneHolder& h) { return h.scene.time; })
      .def(
          "to_json", [](const SceneHolder& h) { return cli::scene_to_json(h.scene); },
          "The scene as JSON (what `aimppi plan --scene` reads); round-trips exactly.")
      .def_static(
          "from_json",
          [](const std::string& text) {
            SceneHolder h;
            if (Status s = cli::scene_from_json(text, &h.scene, h.map.get()); !s) {
              throw py::value_error(std::string(s.message()));
            }
            return h;
          },
          py::arg("text"), "A scene from its JSON form (to_json); ValueError names what is wrong.")
      .def("__repr__", [](const SceneHolder& h) {
        return "<aimppi.Scene t=" + std::to_string(h.scene.time) + " s, " +
               std::to_string(h.scene.agents.size()) + " agents, " +
               std::to_string(h.map->lanes.size()) + " lanes, route of " +
               std::to_string(h.scene.route.path.size()) + " points>";
      });
}

}  // namespace aimppi::py_core
