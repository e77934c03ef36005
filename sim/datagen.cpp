#include "aimppi/sim/datagen.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/random.hpp"

namespace aimppi::sim {

namespace fs = std::filesystem;

Status DataGenOptions::validate() const {
  if (out_dir.empty())
    return Status(StatusCode::kInvalidOption, "datagen.out_dir: must not be empty");
  if (episodes < 1 || episodes > 10000000)
    return Status::format(StatusCode::kInvalidOption,
                          "datagen.episodes = %d: must be in [1, 10000000]", episodes);
  if (first_index < 0 || first_index > 10000000 - episodes)
    return Status::format(StatusCode::kInvalidOption,
                          "datagen.first_index = %d: must be in [0, 10000000 - episodes]",
                          first_index);
  if (threads < 0 || threads > 1024)
    return Status::format(StatusCode::kInvalidOption, "datagen.threads = %d: must be in [0, 1024]",
                          threads);
  if (!(validation_fraction >= 0.0 && validation_fraction <= 0.5))
    return Status::format(StatusCode::kInvalidOption,
                          "datagen.validation_fraction = %g: must be in [0, 0.5]",
                          validation_fraction);
  if (!(test_fraction >= 0.0 && test_fraction <= 0.5))
    return Status::format(StatusCode::kInvalidOption,
                          "datagen.test_fraction = %g: must be in [0, 0.5]", test_fraction);
  const double w[] = {weight_random, weight_probe, weight_lane_follow, weight_gap_accept,
                      weight_wait};
  double sum = 0.0;
  for (double x : w) {
    if (!(x >= 0.0 && std::isfinite(x)))
      return Status(StatusCode::kInvalidOption, "datagen.weight_*: must be finite and >= 0");
    sum += x;
  }
  if (!(sum > 0.0))
    return Status(StatusCode::kInvalidOption, "datagen.weight_*: must not all be 0");
  return Status::ok();
}

EpisodeSpec draw_episode_spec(const DataGenOptions& o, int index) {
  EpisodeSpec e;
  e.index = index;
  e.seed = mix_seed(o.seed, static_cast<std::uint64_t>(index));
  Rng rng(mix_seed(e.seed, 0x6a7e));
  const auto kind = static_cast<ScenarioKind>(index % 3);  // exact balance of the families
  ScenarioConfig c = default_config(kind);
  c.seed = e.seed;
  c.time_limit = rng.uniform(15.0, 25.0);
  auto& g = c.geometry;
  g.lane_width = rng.uniform(3.0, 4.0);
  g.ego_lane_length = rng.uniform(40.0, 120.0);
  g.ramp_radius = rng.uniform(20.0, 50.0);
  g.ramp_angle = rng.uniform(15.0, 35.0);
  g.ramp_length =
      std::max(15.0, g.ramp_radius * g.ramp_angle * M_PI / 180.0 + 2.0) + rng.uniform(0.0, 40.0);
  g.approach_length = rng.uniform(10.0, 40.0);
  g.turn_radius = rng.uniform(std::max(1.5 * g.lane_width, 7.0), 14.0);
  auto& t = c.traffic;
  // Up to the simulator's 12 vehicles, so that the evaluation's dense
  // streams (9-12 vehicles) are inside the training ranges.
  const int max_count[3] = {12, 12, 12};
  const int min_count[3] = {2, 1, 1};
  const int k = static_cast<int>(kind);
  t.count = min_count[k] + static_cast<int>(rng.index(max_count[k] - min_count[k] + 1));
  t.gap.lo = rng.uniform(3.0, 12.0);
  t.gap.hi = t.gap.lo + rng.uniform(2.0, 15.0);
  const double lead = rng.uniform(-10.0, 25.0);
  t.lead_offset = {lead - 4.0, lead + 4.0};
  const double arrival = rng.uniform(-2.5, 2.5);
  t.arrival_offset = {arrival - 1.0, arrival + 1.0};
  auto& a = c.agents;
  a.desired_speed.lo = rng.uniform(3.0, 14.0);
  a.desired_speed.hi = a.desired_speed.lo + rng.uniform(0.5, 3.0);
  // Half the episodes share one cooperativeness, half draw one per agent.
  const double shared = rng.uniform();
  a.cooperativeness = rng.bernoulli(0.5) ? Range{shared, shared} : Range{0.0, 1.0};
  // Braking for the ego cutting in ranges from weak to firm, so that the
  // data hold cut-ins a driver cannot absorb: with hard braking for every
  // agent a predictor learns that any agent stops for an intruding ego,
  // whatever its cooperativeness, and a planner using it cuts in front of
  // agents that will not yield.
  const double brake = rng.uniform(2.0, 4.0);  // >= yield_decel (1-2), <= max_decel (6-8)
  a.cut_in_decel = {brake, brake + 1.0};
  c.ego.initial_speed = rng.uniform(0.0, 10.0);
  c.ego.target_speed = rng.uniform(4.0, 12.0);
  e.config = c;

  const double w[] = {o.weight_random, o.weight_probe, o.weight_lane_follow, o.weight_gap_accept,
                      o.weight_wait};
  const PolicyKind kinds[] = {PolicyKind::kRandom, PolicyKind::kProbe, PolicyKind::kLaneFollow,
                              PolicyKind::kGapAccept, PolicyKind::kWait};
  const double total = w[0] + w[1] + w[2] + w[3] + w[4];
  double u = rng.uniform() * total;
  e.policy = kinds[4];
  for (int i = 0; i < 5; ++i) {
    if (u < w[i]) {
      e.policy = kinds[i];
      break;
    }
    u -= w[i];
  }
  e.policy_options = draw_policy_options(e.policy, c.time_limit, rng);

  // Split by seed: a hash of the episode seed alone.
  Rng split_rng(mix_seed(e.seed, 0x5b117));
  const double s = split_rng.uniform();
  e.split = s < o.test_fraction                           ? "test"
            : s < o.test_fraction + o.validation_fraction ? "val"
                                                          : "train";
  return e;
}

namespace {

struct Row {
  std::string line;  // manifest.csv line
  Status status;
  long long bytes = 0;
  int steps = 0;
  bool done = false, collision = false, deadlock = false, independent = false;
};

Row run_one(const DataGenOptions& o, int index) {
  Row row;
  const EpisodeSpec spec = draw_episode_spec(o, index);
  Scenario sc;
  if (Status s = build_scenario(spec.config, &sc); !s) {
    row.status = s;
    return row;
  }
  auto policy = make_policy(spec.policy, spec.policy_options);
  EpisodeLog log;
  RunOptions run;
  run.post_collision_time = 3.0;  // keep the failed stops (RunOptions)
  if (Status s = run_episode(sc, *policy, run, spec.seed, &log); !s) {
    row.status = s;
    return row;
  }
  const Metrics m = compute_metrics(sc, log);
  char name[32];
  std::snprintf(name, sizeof(name), "ep_%07d.npz", index);
  const std::string rel = spec.split + "/" + name;
  nlohmann::json extra;
  extra["dataset_index"] = index;
  extra["dataset_seed"] = o.seed;
  extra["split"] = spec.split;
  extra["metrics"] = {{"mean_velocity", m.mean_velocity},
                      {"task_done", m.task_done},
                      {"task_time", m.task_time},
                      {"gap_after_merge", m.gap_after_merge},
                      {"collision", m.collision},
                      {"deadlock", m.deadlock},
                      {"travelled_distance", m.travelled_distance}};
  if (Status s = write_episode((fs::path(o.out_dir) / rel).string(), sc, log, extra.dump()); !s) {
    row.status = s;
    return row;
  }
  std::error_code ec;
  row.bytes = static_cast<long long>(fs::file_size(fs::path(o.out_dir) / rel, ec));
  row.steps = log.num_steps;
  row.done = m.task_done;
  row.collision = m.collision;
  row.deadlock = m.deadlock;
  row.independent = log.policy_independent;
  double coop = 0.0;
  for (const auto& p : log.agent_params) coop += p.cooperativeness;
  coop /= std::max(1, log.num_agents);
  char buf[512];
  std::snprintf(buf, sizeof(buf), "%d,%s,%llu,%s,%s,%d,%d,%d,%.6f,%s,%d,%d,%d\n", index,
                rel.c_str(), static_cast<unsigned long long>(spec.seed),
                std::string(to_string(spec.config.kind)).c_str(),
                std::string(to_string(spec.policy)).c_str(), row.independent ? 1 : 0, log.num_steps,
                log.num_agents, coop, std::string(to_string(log.termination)).c_str(),
                m.task_done ? 1 : 0, m.collision ? 1 : 0, m.deadlock ? 1 : 0);
  row.line = buf;
  return row;
}

}  // namespace

Status generate_dataset(const DataGenOptions& o, const std::function<void(int, int)>& progress,
                        DataGenSummary* summary) {
  if (Status s = o.validate(); !s) return s;
  std::error_code ec;
  for (const char* split : {"train", "val", "test"}) {
    fs::create_directories(fs::path(o.out_dir) / split, ec);
    if (ec) {
      return Status::format(StatusCode::kIoError, "cannot create '%s/%s': %s", o.out_dir.c_str(),
                            split, ec.message().c_str());
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Row> rows(static_cast<std::size_t>(o.episodes));
  std::mutex mu;
  int finished = 0;
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, o.episodes, 1),
                      [&](const tbb::blocked_range<int>& r) {
                        for (int i = r.begin(); i != r.end(); ++i) {
                          rows[static_cast<std::size_t>(i)] = run_one(o, o.first_index + i);
                          std::lock_guard<std::mutex> lock(mu);
                          ++finished;
                          if (progress) progress(finished, o.episodes);
                        }
                      });
  });
  // The first failure by index, so the reported error does not depend on scheduling.
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].status) {
      return Status::format(rows[i].status.code(), "episode %zu: %s", i + o.first_index,
                            std::string(rows[i].status.message()).c_str());
    }
  }
  DataGenSummary sum;
  sum.episodes = o.episodes;
  std::string manifest =
      "index,file,seed,scenario,policy,independent,steps,agents,mean_coop,termination,task_done,"
      "collision,deadlock\n";
  for (int i = 0; i < o.episodes; ++i) {
    const Row& r = rows[static_cast<std::size_t>(i)];
    manifest += r.line;
    const EpisodeSpec spec = draw_episode_spec(o, o.first_index + i);
    (spec.split == "train" ? sum.train : spec.split == "val" ? sum.val : sum.test)++;
    sum.per_scenario[static_cast<int>(spec.config.kind)]++;
    sum.per_policy[static_cast<int>(spec.policy)]++;
    sum.independent += r.independent;
    sum.task_done += r.done;
    sum.collisions += r.collision;
    sum.deadlocks += r.deadlock;
    sum.steps += r.steps;
    sum.bytes += r.bytes;
  }
  nlohmann::json info;
  info["format"] = "aimppi-dataset";
  info["version"] = 1;
  info["episodes"] = o.episodes;
  if (o.first_index > 0) info["first_index"] = o.first_index;  // a shard (aimppi.sweep gen-data)
  info["seed"] = o.seed;
  info["dt"] = 0.1;
  info["splits"] = {{"train", sum.train}, {"val", sum.val}, {"test", sum.test}};
  info["validation_fraction"] = o.validation_fraction;
  info["test_fraction"] = o.test_fraction;
  info["policy_weights"] = {{"random", o.weight_random},
                            {"probe", o.weight_probe},
                            {"lane-follow", o.weight_lane_follow},
                            {"gap-accept", o.weight_gap_accept},
                            {"wait", o.weight_wait}};
  info["scenarios"] = {{"adjacent-merge", sum.per_scenario[0]},
                       {"onramp-merge", sum.per_scenario[1]},
                       {"left-turn", sum.per_scenario[2]}};
  info["policies"] = {{"lane-follow", sum.per_policy[0]},
                      {"gap-accept", sum.per_policy[1]},
                      {"probe", sum.per_policy[2]},
                      {"wait", sum.per_policy[3]},
                      {"random", sum.per_policy[4]}};
  info["agent_independent_episodes"] = sum.independent;
  info["task_done"] = sum.task_done;
  info["collisions"] = sum.collisions;
  info["deadlocks"] = sum.deadlocks;
  info["steps"] = sum.steps;
  info["episode_bytes"] = sum.bytes;
  for (const auto& [name, text] :
       {std::pair<const char*, std::string>{"manifest.csv", manifest},
        std::pair<const char*, std::string>{"dataset.json", info.dump(2) + "\n"}}) {
    const std::string path = (fs::path(o.out_dir) / name).string();
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) return Status::format(StatusCode::kIoError, "cannot open '%s'", path.c_str());
    const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    const bool closed = std::fclose(f) == 0;
    if (!wrote || !closed)
      return Status::format(StatusCode::kIoError, "cannot write '%s'", path.c_str());
  }
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (summary != nullptr) *summary = sum;
  return Status::ok();
}

}  // namespace aimppi::sim
