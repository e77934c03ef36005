// aimppi._core.sim: scenario configurations (as JSON text, the form of
// scenarios/*.json) and closed-loop episodes. The Python side (aimppi/sim.py)
// turns the JSON into dicts and the episode archive into numpy arrays.
#include <memory>
#include <string>

#include "aimppi/sim/datagen.hpp"
#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/npz.hpp"
#include "aimppi/sim/planner_controller.hpp"
#include "aimppi/sim/scenario.hpp"
#include "core.hpp"
#include "eval_run.hpp"
#include "metrics_json.hpp"

namespace aimppi::py_core {

namespace {

sim::ScenarioKind kind_of(const std::string& family) {
  const auto kind = sim::parse_scenario_kind(family);
  if (!kind) {
    throw py::value_error("scenario family '" + family +
                          "' must be adjacent-merge, onramp-merge or left-turn");
  }
  return *kind;
}

sim::ScenarioConfig config_of(const std::string& json) {
  sim::ScenarioConfig c;
  if (Status s = sim::scenario_from_json(json, &c); !s) {
    throw py::value_error("scenario: " + std::string(s.message()));
  }
  return c;
}

std::string with_overrides(const std::string& family, const std::string& overrides) {
  const sim::ScenarioConfig base = sim::default_config(kind_of(family));
  if (overrides.empty()) return sim::scenario_to_json(base);
  sim::ScenarioConfig out;
  if (Status s = sim::scenario_from_json(overrides, base, &out); !s) {
    throw py::value_error("scenario overrides: " + std::string(s.message()));
  }
  return sim::scenario_to_json(out);
}

// A run set's seeds base_seed .. base_seed + runs - 1 stay below 2^62 (the
// seeds `aimppi run --seed` takes).
void check_set(std::uint64_t base_seed, int runs) {
  if (runs < 1 || runs > 100000) throw py::value_error("runs must be in [1, 100000]");
  if (base_seed > (std::uint64_t{1} << 62) - static_cast<std::uint64_t>(runs)) {
    throw py::value_error("base_seed + runs must be at most 2^62");
  }
}

py::list json_list(const std::vector<sim::ScenarioConfig>& set) {
  py::list out;
  for (const auto& c : set) out.append(sim::scenario_to_json(c));
  return out;
}

// One episode: (metrics JSON, archive bytes); the policy is a built-in one
// when `policy` is set, else the planner with `options` (nested dict).
py::tuple run(const std::string& config_json, const std::string& policy, const py::dict& options) {
  const sim::ScenarioConfig config = config_of(config_json);
  std::unique_ptr<sim::EgoController> controller;
  if (!policy.empty()) {
    const auto kind = sim::parse_policy_kind(policy);
    if (!kind) {
      throw py::value_error("policy '" + policy +
                            "' must be lane-follow, gap-accept, probe, wait or random");
    }
    controller = sim::make_policy(*kind, sim::default_policy_options(*kind));
  } else {
    controller = std::make_unique<sim::PlannerController>(options_from_dict(options));
  }
  sim::Scenario scenario;
  sim::EpisodeLog log;
  sim::NpzWriter archive;
  std::string metrics;
  Status s;
  {
    py::gil_scoped_release release;
    s = sim::build_scenario(config, &scenario);
    if (s) s = sim::run_episode(scenario, *controller, sim::RunOptions(), config.seed, &log);
    if (s) {
      nlohmann::json extra;
      extra["metrics"] = cli::metrics_json(sim::compute_metrics(scenario, log));
      metrics = extra["metrics"].dump();
      s = sim::episode_archive(scenario, log, extra.dump(), &archive);
    }
  }
  if (!s) throw std::runtime_error("episode: " + std::string(s.message()));
  const std::vector<std::uint8_t> bytes = archive.bytes();
  return py::make_tuple(metrics,
                        py::bytes(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// A training data set, or a shard of one (aimppi gen-data): its
// dataset.json, as JSON text.
std::string generate(const std::string& out_dir, int episodes, int first_index, std::uint64_t seed,
                     int threads) {
  sim::DataGenOptions o;
  o.out_dir = out_dir;
  o.episodes = episodes;
  o.first_index = first_index;
  o.seed = seed;
  o.threads = threads;
  if (Status s = o.validate(); !s) throw py::value_error(std::string(s.message()));
  Status s;
  {
    py::gil_scoped_release release;
    s = sim::generate_dataset(o, nullptr, nullptr);
  }
  if (!s) throw std::runtime_error("gen-data: " + std::string(s.message()));
  return cli::read_text(std::filesystem::path(out_dir) / "dataset.json");
}

}  // namespace

void bind_sim(py::module_& m) {
  m.def("config", &with_overrides, py::arg("family"), py::arg("overrides") = std::string(),
        "The scenario family's defaults with `overrides` (JSON text, the form of "
        "scenarios/*.json) as checked JSON; ValueError names a bad key or value.");
  m.def(
      "normalise", [](const std::string& json) { return sim::scenario_to_json(config_of(json)); },
      py::arg("config"), "A complete scenario JSON, checked and written in full.");
  m.def(
      "standard_runs",
      [](const std::string& family, std::uint64_t base_seed, int runs) {
        check_set(base_seed, runs);
        return json_list(sim::standard_runs(kind_of(family), base_seed, runs));
      },
      py::arg("family"), py::arg("base_seed") = 1000, py::arg("runs") = 20,
      "The sweep set: run i has seed base_seed + i and every agent's c = 1 - i / (runs - 1).");
  m.def(
      "drawn_runs",
      [](const std::string& config_json, std::uint64_t base_seed, int runs) {
        check_set(base_seed, runs);
        return json_list(sim::drawn_runs(config_of(config_json), base_seed, runs));
      },
      py::arg("config"), py::arg("base_seed") = sim::kDrawnBaseSeed, py::arg("runs") = 100,
      "The drawn set of a configuration: run i has seed base_seed + i, each agent's c drawn.");
  m.def("generate_dataset", &generate, py::arg("out_dir"), py::arg("episodes"),
        py::arg("first_index") = 0, py::arg("seed") = 1, py::arg("threads") = 1,
        "Writes episodes first_index .. first_index + episodes - 1 of the training set of "
        "`seed` to out_dir (as aimppi gen-data; GIL released); returns its dataset.json text.");
  m.def("run", &run, py::arg("config"), py::arg("policy") = std::string(),
        py::arg("options") = py::dict(),
        "One closed-loop episode (GIL released): (metrics JSON, the .npz archive's bytes).");
}

}  // namespace aimppi::py_core
