// `aimppi score-set --out DIR`: the predictor's scoring situations
// (sim/replay_set.hpp) over the evaluation scenarios, each situation's two
// replays written as episode files with the situation in their metadata.
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "aimppi/sim/replay_set.hpp"
#include "commands.hpp"

namespace aimppi::cli {

namespace {

namespace fs = std::filesystem;

const char* kScoreSetHelp = R"(usage: aimppi score-set --out DIR [options]

The predictor's scoring situations (docs/model_card.md, "Scored against the
replay"): for each scenario and seed BASE + i (every agent's c drawn on its
own), the probe policy's episode up to its first cue plus --delay seconds
(rounded up to a 0.5 s token boundary), replayed from there under the
assertive (overconfident) and the passive (wait) plan with the true c. The
truth of each plan is whether the ego went first in front of the agent the
assertive plan contests. Writes DIR/<scenario>/s<seed>_{assertive,passive}.npz
(episode files, docs/simulator.md section 7, the situation under the
metadata key "situation") and DIR/set.json.
  --out DIR          output folder (created)
  --scenarios LIST   default adjacent-merge,onramp-merge,left-turn
  --runs N           seeds per scenario (default 300)
  --base-seed N      first seed (default 7000; the evaluation's sets use
                     1000+ and 3000+, tuning 5000-5499 and 9000-9099)
  --delay S          seconds of probing after the first cue (default 2)
  --config-dir DIR   scenario overrides DIR/<scenario>.json (default:
                     scenarios/eval of the source tree)
  --jobs N           threads (default: all cores); the files do not depend on it
  --json             print the summary as one JSON object
)";

struct Slot {
  sim::ScoreSituation situation;
  Status status;
  std::string files[2];
};

}  // namespace

int score_set(const Args& args) {
  if (args.flag("help")) {
    std::cout << kScoreSetHelp;
    return 0;
  }
  args.reject_unknown(
      {"out", "scenarios", "runs", "base-seed", "delay", "config-dir", "jobs", "json", "help"});
  const fs::path out = args.get_string("out", "");
  if (out.empty()) throw UsageError{"--out DIR is required"};
  const int runs = static_cast<int>(args.get_int("runs", 300, 1, 100000));
  const auto base_seed = static_cast<std::uint64_t>(args.get_int("base-seed", 7000, 0, 1LL << 40));
  sim::ScoreSetOptions o;
  o.delay = args.get_double("delay", o.delay, 0.0, 10.0);
  if (Status s = o.validate(); !s) throw UsageError{std::string(s.message())};
  const fs::path config_dir =
      args.get_string("config-dir", (fs::path(AIMPPI_SOURCE_DIR) / "scenarios" / "eval").string());
  std::vector<sim::ScenarioConfig> configs;
  for (const auto& name :
       args.get_list("scenarios", {"adjacent-merge", "onramp-merge", "left-turn"})) {
    const auto kind = sim::parse_scenario_kind(name);
    if (!kind) throw UsageError{"--scenarios: '" + name + "' is not a simulator scenario"};
    sim::ScenarioConfig base = sim::default_config(*kind);
    const fs::path file = config_dir / (name + ".json");
    if (fs::exists(file)) {
      if (Status s =
              sim::scenario_from_json(read_text_file(file.string(), "config-dir"), base, &base);
          !s) {
        throw UsageError{file.string() + ": " + std::string(s.message())};
      }
    }
    for (const auto& c : sim::drawn_runs(base, base_seed, runs)) configs.push_back(c);
    std::error_code ec;
    fs::create_directories(out / name, ec);
    if (ec) throw UsageError{"--out " + out.string() + ": cannot create " + name};
  }
  const int jobs = static_cast<int>(args.get_int("jobs", 0, 0, 256));
  tbb::global_control limit(
      tbb::global_control::max_allowed_parallelism,
      jobs > 0 ? static_cast<std::size_t>(jobs) : tbb::info::default_concurrency());
  std::vector<Slot> slots(configs.size());
  tbb::parallel_for(std::size_t{0}, configs.size(), [&](std::size_t i) {
    Slot& slot = slots[i];
    sim::EpisodeLog logs[2];
    slot.status = sim::make_score_situation(configs[i], o, &slot.situation, &logs[0], &logs[1]);
    if (!slot.status) return;
    sim::Scenario sc;
    slot.status = sim::build_scenario(configs[i], &sc);
    const char* plan[2] = {"assertive", "passive"};
    for (int p = 0; p < 2 && slot.status; ++p) {
      const std::string rel =
          slot.situation.scenario + "/s" + std::to_string(configs[i].seed) + "_" + plan[p] + ".npz";
      slot.status = sim::write_episode((out / rel).string(), sc, logs[p],
                                       "{\"situation\":" + slot.situation.to_json() + "}");
      slot.files[p] = rel;
    }
  });

  nlohmann::json set = {{"format", "aimppi-score-set"},
                        {"version", 1},
                        {"base_seed", base_seed},
                        {"runs", runs},
                        {"delay", o.delay},
                        {"situations", nlohmann::json::array()},
                        {"skipped", nlohmann::json::object()}};
  std::map<std::string, std::map<std::string, int>> counts;  // scenario -> what -> n
  for (std::size_t i = 0; i < slots.size(); ++i) {
    const std::string scenario(sim::to_string(configs[i].kind));
    if (!slots[i].status) {
      ++counts[scenario]["skipped"];
      set["skipped"][scenario].push_back(
          {{"seed", configs[i].seed}, {"why", std::string(slots[i].status.message())}});
      continue;
    }
    auto j = nlohmann::json::parse(slots[i].situation.to_json());
    j["files"] = {{"assertive", slots[i].files[0]}, {"passive", slots[i].files[1]}};
    set["situations"].push_back(j);
    auto& c = counts[scenario];
    ++c["situations"];
    c["assertive_went_first"] += slots[i].situation.assertive.outcome.went_first;
    c["passive_went_first"] += slots[i].situation.passive.outcome.went_first;
    c["assertive_collision"] += slots[i].situation.assertive.outcome.collision;
  }
  set["counts"] = counts;
  std::ofstream f(out / "set.json");
  f << set.dump(1) << "\n";
  if (!f) {
    std::cerr << "aimppi score-set: cannot write " << (out / "set.json").string() << "\n";
    return 1;
  }
  std::ostringstream t;
  for (const auto& [scenario, c] : counts) {
    auto get = [&](const char* k) {
      const auto it = c.find(k);
      return it == c.end() ? 0 : it->second;
    };
    t << scenario << ": " << get("situations") << " situations (" << get("skipped")
      << " seeds without one); went first: assertive " << get("assertive_went_first")
      << ", passive " << get("passive_went_first") << "; assertive collisions "
      << get("assertive_collision") << "\n";
  }
  emit(args, nlohmann::json{{"out", out.string()}, {"counts", counts}}, t.str());
  return 0;
}

}  // namespace aimppi::cli
