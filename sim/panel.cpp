#include "aimppi/sim/panel.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/random.hpp"
#include "aimppi/sim/replay.hpp"

namespace aimppi::sim {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// One episode of the panel and what the tables need of it.
struct RunRecord {
  Status status;
  Metrics metrics;
  double target_coop = kNan;   // c of the policy's target when it committed (NaN: never)
  bool hit_target = false;     // the collision was with that target
  bool has_situation = false;  // probe runs: a first cue with a target
  Situation situation;
  bool target_positive = false;        // the target's c >= 0.5
  double before = kNan, after = kNan;  // mean deceleration of the target, m/s^2 (NaN: too short)
};

// Mean deceleration of agent index i over steps [a, b] (NaN below 0.5 s).
double mean_decel(const EpisodeLog& log, int i, int a, int b) {
  a = std::max(a, 0);
  b = std::min(b, log.num_steps - 1);
  if (b - a < 5) return kNan;
  return (log.agent(a, i).speed - log.agent(b, i).speed) / ((b - a) * log.dt);
}

int channel(const EpisodeLog& log, const char* name) {
  const auto it = std::find(log.report_channels.begin(), log.report_channels.end(), name);
  return it == log.report_channels.end() ? -1 : static_cast<int>(it - log.report_channels.begin());
}

// The agent the policy decided to go in front of, fixed before the outcome:
// its reported target at the first committed step.
void target_at_commitment(const EpisodeLog& log, RunRecord* r) {
  const int committed = channel(log, "committed"), target = channel(log, "target_id");
  if (committed < 0 || target < 0) return;
  const std::size_t c = log.report_channels.size();
  const auto report = [&](int k, int ch) {
    return log.reports[static_cast<std::size_t>(k) * c + static_cast<std::size_t>(ch)];
  };
  int k0 = -1;
  for (int k = 0; k + 1 < log.num_steps && k0 < 0; ++k) {
    if (report(k, committed) > 0.5) k0 = k;
  }
  if (k0 < 0 || k0 + 1 >= log.num_steps) return;
  const double id = report(k0, target);
  for (int i = 0; i < log.num_agents; ++i) {
    if (log.agent_ids[static_cast<std::size_t>(i)] != static_cast<std::int32_t>(id)) continue;
    r->target_coop = coop_at(log, i, k0);
    r->hit_target = r->metrics.collision && r->metrics.collided_with == log.agent_ids[i];
  }
}

RunRecord run_one(const ScenarioConfig& config, PolicyKind policy, double window) {
  RunRecord r;
  Scenario sc;
  if (!(r.status = build_scenario(config, &sc))) return r;
  const PolicyOptions po = default_policy_options(policy);
  auto controller = make_policy(policy, po);
  EpisodeLog log;
  if (!(r.status = run_episode(sc, *controller, RunOptions(), config.seed, &log))) return r;
  r.metrics = compute_metrics(sc, log);
  target_at_commitment(log, &r);
  if (policy != PolicyKind::kProbe) return r;
  if (!situation_from_log(config, policy, po, log, &r.situation)) return r;
  int i = -1;
  for (int j = 0; j < log.num_agents; ++j) i = log.agent_ids[j] == r.situation.target ? j : i;
  if (i < 0) return r;
  r.has_situation = true;
  r.target_positive = coop_at(log, i, r.situation.step) >= 0.5;
  const int w = static_cast<int>(std::llround(window / log.dt));
  r.before = mean_decel(log, i, r.situation.step - w, r.situation.step);
  r.after = mean_decel(log, i, r.situation.step, r.situation.step + w);
  return r;
}

Rate rate(int k, int n) {
  return Rate{k, n, wilson(k, n)};
}

PolicyRow policy_row(const std::string& scenario, PolicyKind policy, const std::string& set,
                     const std::vector<RunRecord>& runs, const PanelOptions& o) {
  PolicyRow row;
  row.scenario = scenario;
  row.policy = std::string(to_string(policy));
  row.set = set;
  int ok = 0, col = 0, dl = 0, nd = 0, n = 0, low = 0, low_col = 0, high = 0, high_col = 0;
  int t_low = 0, t_low_col = 0, t_high = 0, t_high_col = 0, hit = 0;
  double tt = 0.0;
  for (const RunRecord& r : runs) {
    if (!r.status) {
      ++row.errors;
      continue;
    }
    const Metrics& m = r.metrics;
    ++n;
    ok += m.task_done;
    col += m.collision;
    dl += m.deadlock;
    nd += !m.collision && !m.task_done;
    if (m.task_done) tt += m.task_time;
    if (!std::isnan(m.contested_coop)) {
      if (m.contested_coop <= o.low_coop) ++low, low_col += m.collision;
      if (m.contested_coop >= o.high_coop) ++high, high_col += m.collision;
    }
    if (!std::isnan(r.target_coop)) {
      if (r.target_coop <= o.low_coop) ++t_low, t_low_col += m.collision;
      if (r.target_coop >= o.high_coop) ++t_high, t_high_col += m.collision, hit += r.hit_target;
    }
  }
  row.runs = n;
  row.success = rate(ok, n);
  row.collision = rate(col, n);
  row.deadlock = rate(dl, n);
  row.not_done = rate(nd, n);
  row.collision_low_c = rate(low_col, low);
  row.collision_high_c = rate(high_col, high);
  row.target_low_c = rate(t_low_col, t_low);
  row.target_high_c = rate(t_high_col, t_high);
  row.target_high_c_hit = hit;
  row.task_time_mean = ok > 0 ? tt / ok : kNan;
  return row;
}

ClassifierRow classifier_row(const std::string& scenario, const std::vector<RunRecord>& runs) {
  ClassifierRow row;
  row.scenario = scenario;
  std::vector<double> sb, sa;
  std::vector<bool> lb, la;
  for (const RunRecord& r : runs) {
    if (!r.has_situation) continue;
    ++row.situations;
    if (!std::isnan(r.before)) sb.push_back(r.before), lb.push_back(r.target_positive);
    if (!std::isnan(r.after)) sa.push_back(r.after), la.push_back(r.target_positive);
  }
  row.before_n = static_cast<int>(sb.size());
  row.after_n = static_cast<int>(sa.size());
  row.auc_before = auc(sb, lb);
  row.auc_before_ci = auc_bootstrap(sb, lb, 1000, 11);
  row.auc_after = auc(sa, la);
  row.auc_after_ci = auc_bootstrap(sa, la, 1000, 12);
  return row;
}

// Outcomes of one situation under `plan` with the target's c set to each
// grid value.
struct SituationReplay {
  bool ok = false;
  std::vector<bool> went_first;
  int collisions = 0;
};

SituationReplay replay_situation(const Situation& s, PolicyKind plan, std::int32_t agent,
                                 const std::vector<double>& grid) {
  SituationReplay out;
  for (double c : grid) {
    ReplayOutcome r;
    if (!replay(s, plan, agent, c, &r)) return out;
    out.went_first.push_back(r.went_first);
    out.collisions += r.collision;
  }
  out.ok = true;
  return out;
}

// Bootstrap interval of the replay AUC resampling whole situations (their
// grid values are a fixed design, not independent draws): pairs come in
// blocks of `block` per situation.
Interval auc_cluster_bootstrap(const std::vector<double>& score, const std::vector<bool>& label,
                               std::size_t block, int resamples, std::uint64_t seed) {
  const std::size_t m = block > 0 ? score.size() / block : 0;
  if (m == 0) return {kNan, kNan};
  Rng rng(seed);
  std::vector<double> values, s;
  std::vector<bool> l;
  for (int r = 0; r < resamples; ++r) {
    s.clear();
    l.clear();
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t j = rng.index(static_cast<std::uint32_t>(m));
      s.insert(s.end(), score.begin() + j * block, score.begin() + (j + 1) * block);
      l.insert(l.end(), label.begin() + j * block, label.begin() + (j + 1) * block);
    }
    const double a = auc(s, l);
    if (!std::isnan(a)) values.push_back(a);
  }
  if (values.empty()) return {kNan, kNan};
  std::sort(values.begin(), values.end());
  const auto at = [&](double q) {
    return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1))];
  };
  return {at(0.025), at(0.975)};
}

std::vector<ReplayRow> replay_rows(const std::string& scenario, const std::vector<RunRecord>& runs,
                                   const PanelOptions& o) {
  std::vector<const Situation*> situations;
  for (const RunRecord& r : runs) {
    if (r.has_situation) situations.push_back(&r.situation);
  }
  const PolicyKind plans[2] = {PolicyKind::kOverconfident, PolicyKind::kWait};
  std::vector<SituationReplay> done[2];
  for (auto& d : done) d.resize(situations.size());
  tbb::parallel_for(std::size_t{0}, situations.size(), [&](std::size_t j) {
    // Both plans are judged against the assertive plan's target.
    const std::int32_t target = replay_target(*situations[j], plans[0]);
    if (target < 0) return;
    for (int p = 0; p < 2; ++p) {
      done[p][j] = replay_situation(*situations[j], plans[p], target, o.coop_grid);
    }
  });
  std::vector<ReplayRow> rows;
  for (int p = 0; p < 2; ++p) {
    ReplayRow row;
    row.scenario = scenario;
    row.plan = std::string(to_string(plans[p]));
    row.went_first.assign(o.coop_grid.size(), 0.0);
    std::vector<double> score;
    std::vector<bool> label;
    for (const SituationReplay& r : done[p]) {
      if (!r.ok) {
        ++row.errors;
        continue;
      }
      ++row.situations;
      row.collisions += r.collisions;
      for (std::size_t g = 0; g < o.coop_grid.size(); ++g) {
        score.push_back(r.went_first[g] ? 1.0 : 0.0);
        label.push_back(o.coop_grid[g] >= 0.5);
        row.went_first[g] += r.went_first[g];
      }
    }
    for (double& w : row.went_first) w = row.situations > 0 ? w / row.situations : kNan;
    row.pairs = static_cast<int>(score.size());
    row.auc = auc(score, label);
    row.auc_ci = auc_cluster_bootstrap(score, label, o.coop_grid.size(), 1000,
                                       13 + static_cast<std::uint64_t>(p));
    rows.push_back(row);
  }
  return rows;
}

std::vector<RunRecord> run_set(const std::vector<ScenarioConfig>& set, PolicyKind policy,
                               double window) {
  std::vector<RunRecord> out(set.size());
  tbb::parallel_for(std::size_t{0}, set.size(),
                    [&](std::size_t i) { out[i] = run_one(set[i], policy, window); });
  return out;
}

}  // namespace

Status PanelOptions::validate() const {
  if (bases.empty()) return Status(StatusCode::kInvalidOption, "panel: no scenario");
  if (policies.empty()) return Status(StatusCode::kInvalidOption, "panel: no policy");
  if (runs < 1 || runs > 10000)
    return Status::format(StatusCode::kInvalidOption, "panel.runs = %d: must be in [1, 10000]",
                          runs);
  if (sweep_runs < 0 || sweep_runs > 1000 || sweep_runs == 1)
    return Status::format(StatusCode::kInvalidOption,
                          "panel.sweep_runs = %d: must be 0 or in [2, 1000]", sweep_runs);
  if (coop_grid.empty()) return Status(StatusCode::kInvalidOption, "panel.coop_grid: empty");
  for (double c : coop_grid) {
    if (!(c >= 0.0 && c <= 1.0))
      return Status::format(StatusCode::kInvalidOption, "panel.coop_grid: %g must lie in [0, 1]",
                            c);
  }
  if (!(window > 0.0 && window <= 10.0))
    return Status::format(StatusCode::kInvalidOption, "panel.window = %g: must be in (0, 10]",
                          window);
  if (!(low_coop >= 0.0 && low_coop < high_coop && high_coop <= 1.0))
    return Status::format(StatusCode::kInvalidOption,
                          "panel.low_coop = %g, high_coop = %g: need 0 <= low < high <= 1",
                          low_coop, high_coop);
  for (const auto& b : bases) {
    if (Status s = b.validate(); !s) return s;
  }
  return Status::ok();
}

Status run_panel(const PanelOptions& o, PanelResult* out) {
  if (Status s = o.validate(); !s) return s;
  PanelResult result;
  result.coop_grid = o.coop_grid;
  result.low_coop = o.low_coop;
  result.high_coop = o.high_coop;
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    for (const ScenarioConfig& base : o.bases) {
      const std::string name(to_string(base.kind));
      const auto drawn = drawn_runs(base, o.base_seed, o.runs);
      std::vector<ScenarioConfig> sweep;
      if (o.sweep_runs > 0) {
        for (ScenarioConfig c : standard_runs(base.kind, 1000, o.sweep_runs)) {
          const Range coop = c.agents.cooperativeness;
          const std::uint64_t seed = c.seed;
          c = base;  // the scenario's settings, the sweep's seed and c
          c.seed = seed;
          c.agents.cooperativeness = coop;
          sweep.push_back(c);
        }
      }
      for (PolicyKind p : o.policies) {
        const auto runs = run_set(drawn, p, o.window);
        result.policies.push_back(policy_row(name, p, "drawn", runs, o));
        if (p == PolicyKind::kProbe) {
          result.classifier.push_back(classifier_row(name, runs));
          for (auto& r : replay_rows(name, runs, o)) result.replay.push_back(std::move(r));
        }
        if (!sweep.empty()) {
          result.policies.push_back(policy_row(name, p, "sweep", run_set(sweep, p, o.window), o));
        }
      }
    }
  });
  *out = std::move(result);
  return Status::ok();
}

namespace {

nlohmann::json rate_json(const Rate& r) {
  return {{"k", r.k},
          {"n", r.n},
          {"rate", r.n > 0 ? static_cast<double>(r.k) / r.n : kNan},
          {"ci", {r.ci.lo, r.ci.hi}}};
}

std::string pct(const Rate& r) {
  if (r.n == 0) return "-";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(0);
  s << 100.0 * r.k / r.n << "% [" << 100.0 * r.ci.lo << ", " << 100.0 * r.ci.hi << "] (" << r.k
    << "/" << r.n << ")";
  return s.str();
}

std::string num(double v, int prec = 2) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(prec);
  s << v;
  return s.str();
}

}  // namespace

std::string PanelResult::to_json() const {
  nlohmann::json j;
  j["format"] = "aimppi-panel";
  j["version"] = 1;
  j["coop_grid"] = coop_grid;
  j["policies"] = nlohmann::json::array();
  for (const PolicyRow& r : policies) {
    j["policies"].push_back({{"scenario", r.scenario},
                             {"policy", r.policy},
                             {"set", r.set},
                             {"runs", r.runs},
                             {"errors", r.errors},
                             {"success", rate_json(r.success)},
                             {"collision", rate_json(r.collision)},
                             {"deadlock", rate_json(r.deadlock)},
                             {"not_done", rate_json(r.not_done)},
                             {"collision_low_c", rate_json(r.collision_low_c)},
                             {"collision_high_c", rate_json(r.collision_high_c)},
                             {"collision_target_low_c", rate_json(r.target_low_c)},
                             {"collision_target_high_c", rate_json(r.target_high_c)},
                             {"collision_target_high_c_with_target", r.target_high_c_hit},
                             {"task_time_mean", r.task_time_mean}});
  }
  j["classifier"] = nlohmann::json::array();
  for (const ClassifierRow& r : classifier) {
    j["classifier"].push_back({{"scenario", r.scenario},
                               {"situations", r.situations},
                               {"before_n", r.before_n},
                               {"auc_before", r.auc_before},
                               {"auc_before_ci", {r.auc_before_ci.lo, r.auc_before_ci.hi}},
                               {"after_n", r.after_n},
                               {"auc_after", r.auc_after},
                               {"auc_after_ci", {r.auc_after_ci.lo, r.auc_after_ci.hi}}});
  }
  j["replay"] = nlohmann::json::array();
  for (const ReplayRow& r : replay) {
    j["replay"].push_back({{"scenario", r.scenario},
                           {"plan", r.plan},
                           {"situations", r.situations},
                           {"pairs", r.pairs},
                           {"auc", r.auc},
                           {"auc_ci", {r.auc_ci.lo, r.auc_ci.hi}},
                           {"went_first", r.went_first},
                           {"collisions", r.collisions},
                           {"errors", r.errors}});
  }
  return j.dump(2);
}

std::string PanelResult::to_markdown() const {
  std::ostringstream m;
  m << "| scenario | set | policy | success | collision | deadlock | not done | collision, "
       "contested c low | collision, contested c high | collision, target c low | collision, "
       "target c high | task time [s] |\n"
    << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const PolicyRow& r : policies) {
    m << "| " << r.scenario << " | " << r.set << " | " << r.policy << " | " << pct(r.success)
      << " | " << pct(r.collision) << " | " << pct(r.deadlock) << " | " << pct(r.not_done) << " | "
      << pct(r.collision_low_c) << " | " << pct(r.collision_high_c) << " | " << pct(r.target_low_c)
      << " | " << pct(r.target_high_c) << " | " << num(r.task_time_mean)
      << (r.errors ? " (errors: " + std::to_string(r.errors) + ")" : "") << " |\n";
  }
  m << "\n(c low: <= " << num(low_coop, 1) << ", high: >= " << num(high_coop, 1)
    << "; contested: the agent hit, else gone in front of; target: the policy's target when it "
       "committed)\n";
  m << "\n| scenario | probe situations | AUC before the cue | AUC after the cue |\n"
    << "|---|---|---|---|\n";
  for (const ClassifierRow& r : classifier) {
    m << "| " << r.scenario << " | " << r.situations << " | " << num(r.auc_before) << " ["
      << num(r.auc_before_ci.lo) << ", " << num(r.auc_before_ci.hi) << "] (n " << r.before_n
      << ") | " << num(r.auc_after) << " [" << num(r.auc_after_ci.lo) << ", "
      << num(r.auc_after_ci.hi) << "] (n " << r.after_n << ") |\n";
  }
  m << "\n| scenario | plan | situations | AUC of went-first for c >= 0.5 | went first at c =";
  for (double c : coop_grid) m << " " << num(c, 1);
  m << " | collisions | errors |\n|---|---|---|---|---|---|---|\n";
  for (const ReplayRow& r : replay) {
    m << "| " << r.scenario << " | " << r.plan << " | " << r.situations << " | " << num(r.auc)
      << " [" << num(r.auc_ci.lo) << ", " << num(r.auc_ci.hi) << "] |";
    for (double w : r.went_first) m << " " << num(w);
    m << " | " << r.collisions << " | " << r.errors << " |\n";
  }
  return m.str();
}

}  // namespace aimppi::sim
