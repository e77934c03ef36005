// aimppi._core: the planner, scenes, the simulator's episodes and the
// evaluation's tasks, for the Python package aimppi (docs/python.md).
#include "aimppi/version.hpp"
#include "core.hpp"

PYBIND11_MODULE(_core, m) {
  using namespace aimppi::py_core;
  m.doc() =
      "aimppi's C++ engine: Planner, Scene, Plan, the option table; "
      "submodules sim (episodes) and eval (the evaluation's tasks).";
  m.attr("__version__") = aimppi::kVersionString;
  bind_options(m);
  bind_scene(m);
  bind_planner(m);
  py::module_ sim = m.def_submodule("sim", "Episodes in aimppi's simulator.");
  bind_sim(sim);
  py::module_ eval = m.def_submodule("eval", "The evaluation's tasks and records (aimppi eval).");
  bind_eval(eval);
}
