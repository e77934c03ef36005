// aimppi._core.eval: the tasks of `aimppi eval` for the Dask sweep
// (aimppi/sweep.py). The evaluation is read from the same arguments as the
// command, so the sweep and `aimppi eval` run the same tasks and write the
// same records.
#include <pybind11/stl.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "core.hpp"
#include "eval_records.hpp"
#include "eval_run.hpp"
#include "planner_args.hpp"

namespace aimppi::py_core {

namespace {

class EvalRun {
 public:
  explicit EvalRun(const std::vector<std::string>& argv) {
    try {
      const cli::Args args = cli::parse_command_args(argv);
      setup_ = cli::read_setup(args);
      cli::make_tasks(args, setup_);
    } catch (const cli::UsageError& e) {
      throw py::value_error(e.message);
    }
    id_ = cli::settings_id(setup_.settings);
  }

  py::list tasks() const {
    py::list out;
    for (std::size_t i = 0; i < setup_.tasks.size(); ++i) {
      const cli::Task& t = setup_.tasks[i];
      py::dict d;
      d["index"] = i;
      d["scenario"] = t.scenario;
      d["method"] = t.method;
      d["run"] = t.run;
      d["seed"] = t.config.seed;
      d["key"] = cli::task_key(t.scenario, t.method, t.config.seed);
      out.append(d);
    }
    return out;
  }

  py::list pending() const {
    std::vector<const cli::Task*> todo;
    try {
      todo = cli::pending_tasks(setup_, id_, std::cerr);
    } catch (const cli::UsageError& e) {
      throw py::value_error(e.message);
    }
    py::list out;
    for (const cli::Task* t : todo) out.append(static_cast<std::size_t>(t - setup_.tasks.data()));
    return out;
  }

  std::string run(std::size_t index) const {
    if (index >= setup_.tasks.size()) throw py::index_error("task index out of range");
    py::gil_scoped_release release;
    return cli::run_task(setup_.tasks[index], setup_, id_).dump();
  }

  std::string failed_record(std::size_t index, const std::string& error) const {
    if (index >= setup_.tasks.size()) throw py::index_error("task index out of range");
    return cli::failed_record(setup_.tasks[index], id_, error).dump();
  }

  py::tuple finish() const {
    std::string tables;
    const nlohmann::json summary = cli::finish_eval(setup_, id_, &tables);
    return py::make_tuple(tables, summary.value("complete", false), summary.dump());
  }

  const cli::EvalSetup& setup() const { return setup_; }
  const std::string& id() const { return id_; }

 private:
  cli::EvalSetup setup_;
  std::string id_;
};

}  // namespace

void bind_eval(py::module_& m) {
  py::class_<EvalRun>(m, "EvalRun", R"(An evaluation read from `aimppi eval`'s arguments.

EvalRun(['--out', DIR, '--set', 'drawn', '--runs', '100', ...]): the same
tasks, settings (eval.json) and records as the command. ValueError for a bad
argument.)")
      .def(py::init<const std::vector<std::string>&>(), py::arg("argv"))
      .def_property_readonly("tasks", &EvalRun::tasks,
                             "Every task: index, scenario, method, run, seed, key.")
      .def_property_readonly("settings_id", &EvalRun::id)
      .def_property_readonly("out", [](const EvalRun& e) { return e.setup().out.string(); })
      .def_property_readonly("keep_logs", [](const EvalRun& e) { return e.setup().keep_logs; })
      .def_property_readonly("model_path",
                             [](const EvalRun& e) { return e.setup().base.prediction.model_path; })
      .def("pending", &EvalRun::pending,
           "Creates the folder (eval.json; ValueError if it holds other settings) and returns "
           "the indices of the tasks without a valid record in runs.jsonl.")
      .def("run", &EvalRun::run, py::arg("index"),
           "Runs one task (GIL released) and returns its runs.jsonl record as JSON text.")
      .def("failed_record", &EvalRun::failed_record, py::arg("index"), py::arg("error"),
           "The runs.jsonl record of a task that raised: its fields and `error`, as JSON text.")
      .def("finish", &EvalRun::finish,
           "Writes summary.json and tables.md from runs.jsonl: (tables, complete, summary JSON).");
}

}  // namespace aimppi::py_core
