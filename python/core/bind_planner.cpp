// aimppi.Planner and aimppi.Plan. plan() releases the GIL while the C++
// planner runs, so planners on other Python threads run in parallel.
#include <memory>
#include <mutex>
#include <string>

#include "aimppi/planner.hpp"
#include "core.hpp"

namespace aimppi::py_core {

namespace {

// A Plan copied into Python objects (numpy arrays, dicts, numbers).
struct PyPlan {
  std::string status, message, outcome;
  bool fallback = false, degraded = false, over_budget = false, usable = false;
  py::array_t<double> controls, trajectory, collision_profile, intent_probs;
  py::array_t<std::int32_t> intent_ids, cluster_sizes;
  py::array_t<std::uint32_t> intent_ood;
  py::dict costs, times;
  std::uint64_t cycle = 0;
  double min_cost = 0, mean_cost = 0, effective_sample_size = 0, temperature = 0;
  int clusters = 0, ood_agents = 0, recovery_samples = 0;
  std::uint32_t ood_reasons = 0;
  bool out_of_distribution = false;
  double counted_flops = 0, counted_risk_flops = 0;
};

PyPlan to_python(const Plan& plan) {
  PyPlan p;
  p.status = std::string(to_string(plan.status.code()));
  p.message = std::string(plan.status.message());
  p.outcome = std::string(to_string(plan.outcome()));
  p.fallback = plan.fallback;
  p.degraded = plan.degraded;
  p.over_budget = plan.over_budget;
  p.usable = plan.usable();
  const auto T = static_cast<py::ssize_t>(plan.controls.size());
  p.controls = py::array_t<double>({T, py::ssize_t{2}});
  auto c = p.controls.mutable_unchecked<2>();
  for (py::ssize_t t = 0; t < T; ++t) {
    c(t, 0) = plan.controls[t].accel;
    c(t, 1) = plan.controls[t].steering_rate;
  }
  const auto S = static_cast<py::ssize_t>(plan.trajectory.size());
  p.trajectory = py::array_t<double>({S, py::ssize_t{5}});
  auto s = p.trajectory.mutable_unchecked<2>();
  for (py::ssize_t t = 0; t < S; ++t) {
    const EgoState& e = plan.trajectory[t];
    s(t, 0) = e.x, s(t, 1) = e.y, s(t, 2) = e.heading, s(t, 3) = e.speed, s(t, 4) = e.steering;
  }
  const Diagnostics& d = plan.diagnostics;
  p.collision_profile = py::array_t<double>(static_cast<py::ssize_t>(d.collision_profile.size()),
                                            d.collision_profile.data());
  const auto n = static_cast<py::ssize_t>(d.intent_count);
  p.intent_ids = py::array_t<std::int32_t>(n);
  p.intent_ood = py::array_t<std::uint32_t>(n);
  p.intent_probs = py::array_t<double>({n, py::ssize_t{3}});
  auto probs = p.intent_probs.mutable_unchecked<2>();
  for (py::ssize_t a = 0; a < n; ++a) {
    const AgentIntent& i = d.intents[static_cast<std::size_t>(a)];
    p.intent_ids.mutable_at(a) = i.id;
    p.intent_ood.mutable_at(a) = i.ood;
    probs(a, 0) = i.p_yield, probs(a, 1) = i.p_proceed, probs(a, 2) = i.p_no_conflict;
  }
  p.cluster_sizes = py::array_t<std::int32_t>(static_cast<py::ssize_t>(d.cluster_sizes.size()));
  for (std::size_t k = 0; k < d.cluster_sizes.size(); ++k) {
    p.cluster_sizes.mutable_at(static_cast<py::ssize_t>(k)) = d.cluster_sizes[k];
  }
  p.costs["tracking"] = d.chosen.tracking;
  p.costs["speed"] = d.chosen.speed;
  p.costs["effort"] = d.chosen.effort;
  p.costs["terminal"] = d.chosen.terminal;
  p.costs["risk"] = d.chosen.risk;
  p.costs["total"] = d.chosen.total();
  const StageTimes& st = d.times;
  for (const auto& [k, v] : {std::pair{"prepare_ms", st.prepare_ms},
                             {"rollout_ms", st.rollout_ms},
                             {"encode_ms", st.encode_ms},
                             {"cluster_ms", st.cluster_ms},
                             {"predict_ms", st.predict_ms},
                             {"risk_ms", st.risk_ms},
                             {"update_ms", st.update_ms},
                             {"total_ms", st.total_ms},
                             {"predict_work_ms", st.predict_work_ms},
                             {"risk_work_ms", st.risk_work_ms}}) {
    p.times[k] = v;
  }
  p.cycle = d.cycle;
  p.min_cost = d.min_cost;
  p.mean_cost = d.mean_cost;
  p.effective_sample_size = d.effective_sample_size;
  p.temperature = d.temperature;
  p.clusters = d.clusters;
  p.ood_agents = d.ood_agents;
  p.recovery_samples = d.recovery_samples;
  p.ood_reasons = d.ood_reasons;
  p.out_of_distribution = d.out_of_distribution;
  p.counted_flops = d.counted_flops;
  p.counted_risk_flops = d.counted_risk_flops;
  return p;
}

// Options from a positional dict and keyword arguments: a keyword's group
// dict is merged into the positional one field by field, a keyword wins.
PlannerOptions gather(const py::object& options, const py::kwargs& kwargs) {
  py::dict all;
  if (!options.is_none()) {
    if (!py::isinstance<py::dict>(options)) {
      throw py::type_error("options must be a dict, got " +
                           std::string(py::str(py::type::of(options).attr("__name__"))));
    }
    for (const auto& item : options.cast<py::dict>()) all[item.first] = item.second;
  }
  for (const auto& item : kwargs) {
    if (all.contains(item.first) && py::isinstance<py::dict>(all[item.first]) &&
        py::isinstance<py::dict>(item.second)) {
      py::dict merged;
      for (const auto& f : all[item.first].cast<py::dict>()) merged[f.first] = f.second;
      for (const auto& f : item.second.cast<py::dict>()) merged[f.first] = f.second;
      all[item.first] = merged;
    } else {
      all[item.first] = item.second;
    }
  }
  return options_from_dict(all);
}

// The Python Planner: the C++ planner and a lock, so that threads sharing
// one planner take turns (the C++ planner returns a reference to its own
// plan, which the next cycle overwrites: it is copied under the lock).
struct PyPlanner {
  std::unique_ptr<Planner> planner;
  std::mutex mutex;
};

}  // namespace

void bind_planner(py::module_& m) {
  py::class_<PyPlan>(m, "Plan", R"(One planning cycle's result (a copy; SI units).

status: 'ok' or the error code's name; message: what went wrong; fallback:
the braking plan was returned (usable is its negation); degraded /
over_budget: the time budget's responses; outcome: 'optimised',
'over_budget', 'degraded' or 'fallback'.
controls (T, 2) [accel m/s^2, steering rate rad/s], controls[0] to apply
now; trajectory (T+1, 5) [x, y, heading, speed, steering], row 0 the
measured state; intent_ids (n,), intent_probs (n, 3) [p_yield, p_proceed,
p_no_conflict] and intent_ood (n,) reason bits per predicted agent;
collision_profile (T,) per-step collision probability of the plan;
costs {tracking, speed, effort, terminal, risk, total}; times (ms per stage).)")
      .def_readonly("status", &PyPlan::status)
      .def_readonly("message", &PyPlan::message)
      .def_readonly("outcome", &PyPlan::outcome)
      .def_readonly("fallback", &PyPlan::fallback)
      .def_readonly("degraded", &PyPlan::degraded)
      .def_readonly("over_budget", &PyPlan::over_budget)
      .def_readonly("usable", &PyPlan::usable)
      .def_readonly("controls", &PyPlan::controls)
      .def_readonly("trajectory", &PyPlan::trajectory)
      .def_readonly("collision_profile", &PyPlan::collision_profile)
      .def_readonly("intent_ids", &PyPlan::intent_ids)
      .def_readonly("intent_probs", &PyPlan::intent_probs)
      .def_readonly("intent_ood", &PyPlan::intent_ood)
      .def_readonly("cluster_sizes", &PyPlan::cluster_sizes)
      .def_readonly("costs", &PyPlan::costs)
      .def_readonly("times", &PyPlan::times)
      .def_readonly("cycle", &PyPlan::cycle)
      .def_readonly("min_cost", &PyPlan::min_cost)
      .def_readonly("mean_cost", &PyPlan::mean_cost)
      .def_readonly("effective_sample_size", &PyPlan::effective_sample_size)
      .def_readonly("temperature", &PyPlan::temperature)
      .def_readonly("clusters", &PyPlan::clusters)
      .def_readonly("ood_agents", &PyPlan::ood_agents)
      .def_readonly("recovery_samples", &PyPlan::recovery_samples)
      .def_readonly("ood_reasons", &PyPlan::ood_reasons)
      .def_readonly("out_of_distribution", &PyPlan::out_of_distribution)
      .def_readonly("counted_flops", &PyPlan::counted_flops)
      .def_readonly("counted_risk_flops", &PyPlan::counted_risk_flops)
      .def("__repr__", [](const PyPlan& p) {
        return "<aimppi.Plan " + p.outcome + " status=" + p.status + ", " +
               std::to_string(p.controls.shape(0)) + " controls>";
      });

  const std::string planner_doc = std::string(R"(The aimppi planner (docs/planner.md).

Planner(options=None, **kwargs): options a nested dict mirroring
PlannerOptions ({'mppi': {'samples': 512}, 'method': 'b1'}) or dotted keys
({'mppi.samples': 512}); keyword arguments take the same form (mppi={...},
method='ours'). Unset fields keep their defaults; aimppi.option_table()
lists every field with its default, bounds and unit. An unknown key or a
value out of range raises ValueError naming the field and its range.
The model file (prediction.model_path) is loaded here; if that fails,
setup_status says why and every plan is the flagged fallback.
Threads sharing one planner take turns; one planner per thread plans in
parallel.

Every option, with its default, bounds and unit (SI; angles in rad):
)") + options_help();
  py::class_<PyPlanner>(m, "Planner", planner_doc.c_str())
      .def(py::init([](const py::object& options, const py::kwargs& kwargs) {
             const PlannerOptions o = gather(options, kwargs);
             auto p = std::make_unique<PyPlanner>();
             py::gil_scoped_release release;
             p->planner = std::make_unique<Planner>(o);
             return p;
           }),
           py::arg("options") = py::none())
      .def(
          "plan",
          [](PyPlanner& p, const SceneHolder& scene) {
            Plan plan;
            {
              py::gil_scoped_release release;
              std::lock_guard<std::mutex> lock(p.mutex);
              plan = p.planner->plan(scene.scene);
            }
            return to_python(plan);
          },
          py::arg("scene"),
          "Plans one cycle on `scene` (the GIL is released meanwhile). Bad input gives the "
          "flagged fallback plan, not an exception.")
      .def(
          "reset",
          [](PyPlanner& p) {
            py::gil_scoped_release release;
            std::lock_guard<std::mutex> lock(p.mutex);
            return std::string(p.planner->reset().message());
          },
          "Forgets the warm start and the cycle count.")
      .def_property_readonly(
          "setup_status",
          [](const PyPlanner& p) {
            const Status& s = p.planner->setup_status();
            return s ? std::string("ok")
                     : std::string(to_string(s.code())) + ": " + std::string(s.message());
          },
          "'ok', or why setup failed (every plan is then the fallback).")
      .def_property_readonly(
          "options", [](const PyPlanner& p) { return options_to_dict(p.planner->options()); },
          "The options in use, as a nested dict.")
      .def_property_readonly(
          "kernel_isa", [](const PyPlanner& p) { return std::string(p.planner->kernel_isa()); });
}

}  // namespace aimppi::py_core
