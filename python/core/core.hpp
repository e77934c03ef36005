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
// Every option as text, one per line: "name = default  bounds  unit  help"
// (the tail of help(aimppi.Planner)).
std::string options_help();

// A Scene with the Map it points to (the Python Scene object).
struct SceneHolder {
  Scene scene;
  std::shared_ptr<Map> map = std::make_shared<Map>();
};

// Python numbers as the module reads them: ints and numpy integer scalars
// (never bool or numpy.bool_); reals are those and floats and numpy floating
// scalars.
bool is_py_integer(const py::handle& v);
bool is_py_real(const py::handle& v);
// The integer's value when it fits in [lo, hi]; false otherwise (too big,
// too small). Only for is_py_integer() values.
bool py_integer_in(const py::handle& v, long long lo, long long hi, long long* out);
// repr(v), for messages.
std::string py_repr(const py::handle& v);

void bind_options(py::module_& m);
void bind_scene(py::module_& m);
void bind_planner(py::module_& m);
void bind_sim(py::module_& m);
void bind_eval(py::module_& m);

}  // namespace aimppi::py_core
