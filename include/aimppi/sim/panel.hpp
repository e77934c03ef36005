// The scripted policy panel: checks, without any learned model, that the
// simulator's world rewards probing (docs/simulator.md, "The policy panel").
// Per scenario it runs the built-in policies over the drawn set (every
// agent's c drawn on its own) and the standard 20-run sweep, and measures
//   - rates with Wilson 95 % intervals (success, collision, deadlock, task
//     not done), the collision rate split by the contested agent's c;
//   - hidden, then revealed: the AUC of a kinematic classifier (the target
//     agent's mean deceleration over a window) for c >= 0.5, from the window
//     before the probing ego's first cue and the window after it;
//   - outcome decided by c: the counterfactual replay (sim/replay.hpp) of each
//     probing situation (the probe's first cue) under the assertive
//     (overconfident) and the passive (wait) plan with the target agent's c
//     set to each grid value, and the AUC of the outcome "the ego went first
//     in front of the target" for c >= 0.5.
// Thread-safety: run_panel runs its own oneTBB arena.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "aimppi/sim/controller.hpp"
#include "aimppi/sim/scenario.hpp"
#include "aimppi/sim/stats.hpp"
#include "aimppi/status.hpp"

namespace aimppi::sim {

struct PanelOptions {
  std::vector<ScenarioConfig> bases;  // one per scenario: its family defaults plus overrides
  std::vector<PolicyKind> policies = {PolicyKind::kOverconfident, PolicyKind::kWait,
                                      PolicyKind::kProbe};
  int runs = 100;                            // drawn set size, 1..10000
  std::uint64_t base_seed = kDrawnBaseSeed;  // drawn set seeds base_seed + i
  int sweep_runs = 20;                       // standard sweep size (0: none), seeds 1000 + i
  std::vector<double> coop_grid = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0};
  double window = 2.0;     // s, classifier windows before and after the first cue, (0, 10]
  double low_coop = 0.3;   // contested agents with c <= this are "non-cooperative"
  double high_coop = 0.7;  // ... with c >= this "cooperative"
  int threads = 0;         // 0: all cores
  Status validate() const;
};

struct Rate {
  int k = 0, n = 0;
  Interval ci;  // Wilson 95 %
};

struct PolicyRow {
  std::string scenario, policy, set;  // set: "drawn" or "sweep"
  int runs = 0;
  Rate success, collision, deadlock, not_done;  // not_done: no collision, task not done
  Rate collision_low_c, collision_high_c;       // by the contested agent's c (outcome-based)
  Rate target_low_c, target_high_c;             // by the c of the policy's target when it
                                                // committed (fixed before the outcome)
  int target_high_c_hit = 0;                    // of those high-c collisions, with that target
  double task_time_mean = 0.0;                  // s over the successful runs (NaN: none)
  int errors = 0;
};

struct ClassifierRow {
  std::string scenario;
  int situations = 0;       // probe runs with a cue and a target
  int before_n = 0;         // ... with at least 0.5 s of motion before the cue
  double auc_before = 0.0;  // NaN when a class is empty
  Interval auc_before_ci;   // bootstrap 95 %
  int after_n = 0;
  double auc_after = 0.0;
  Interval auc_after_ci;
};

struct ReplayRow {
  std::string scenario, plan;  // plan: "overconfident" (assertive) or "wait" (passive)
  int situations = 0, pairs = 0;
  double auc = 0.0;
  Interval auc_ci;                 // bootstrap 95 %, resampling situations
  std::vector<double> went_first;  // per coop_grid value: share of situations
  int collisions = 0;              // over all pairs
  int errors = 0;                  // situations whose replay failed (left out)
};

struct PanelResult {
  std::vector<PolicyRow> policies;
  std::vector<ClassifierRow> classifier;
  std::vector<ReplayRow> replay;
  std::vector<double> coop_grid;
  double low_coop = 0.3, high_coop = 0.7;  // the bins of the collision splits
  std::string to_json() const;
  std::string to_markdown() const;
};

Status run_panel(const PanelOptions& options, PanelResult* out);

}  // namespace aimppi::sim
