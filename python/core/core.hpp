// The compiled module aimppi._core (pybind11): declarations shared by its
// translation units. Every function here runs with the GIL held unless it
// says otherwise.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>

#include "aimppi/options.hpp"
#include "aimppi/types.hpp"

namespace aimppi::py_core {

namespace py = pybind11;

// PlannerOptions from a nested dict ({"mppi": {"samples": 512}}), dotted keys
// ({"mppi.samples": 512}) or both, on top of the defaults (with the shipped
// model, as the aimppi program finds it); every value is
// checked against the option table and the whole against validate(). Raises
// ValueError naming the field and its range, TypeError for a wrong type.
PlannerOptions options_from_dict(const py::dict& d);
// The nested dict of every field.
py::dict options_to_dict(const PlannerOptions& o);

// A Scene with the Map it points to (the Python Scene object).
struct SceneHolder {
  Scene scene;
  std::shared_ptr<Map> map = std::make_shared<Map>();
};

void bind_options(py::module_& m);
void bind_scene(py::module_& m);
void bind_planner(py::module_& m);
void bind_sim(py::module_& m);
void bind_eval(py::module_& m);

}  // namespace aimppi::py_core
