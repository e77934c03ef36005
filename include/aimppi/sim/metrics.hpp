// Per-run metrics of an episode (definitions in docs/simulator.md) and their
// summary over a set of runs. Computed from the log alone (plus the scenario
// geometry), so crafted logs can be checked by hand.
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <vector>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/scenario.hpp"

namespace aimppi::sim {

struct MetricOptions {
  double merge_hold_time = 1.0;     // s in the target lane to count as merged
  double stop_speed = 0.5;          // m/s: below this the ego counts as stopped
  double deadlock_stop_time = 3.0;  // s stopped (conflict unresolved) that is a deadlock
  double gap_window = 2.0;          // s after the merge over which the gap minimum is taken
  double blocked_distance = 10.0;   // m: a slow vehicle this close ahead in the ego's own lane
                                    // means the ego is queued, not deadlocked
};

enum class DeadlockReason : std::uint8_t { kNone = 0, kTimeLimit = 1, kStopped = 2 };

struct Metrics {
  double duration = 0.0;            // s, (K - 1) dt
  double mean_velocity = 0.0;       // m/s, mean ego speed over the K states
  double travelled_distance = 0.0;  // m, path length of the rear axle
  bool task_done = false;           // merged / turn cleared before any collision
  double task_time = 0.0;           // s, merge instant or time the turn was cleared (NaN: not done)
  double gap_after_merge = 0.0;     // m, bumper gap to the target vehicle (NaN: n/a)
  std::int32_t target_vehicle = -1;  // id of the target vehicle (-1: none)
  bool collision = false;
  double collision_time = 0.0;     // s (NaN: none)
  std::int32_t collided_with = 0;  // agent id, or kBarrierId0 - b for barrier b
  bool deadlock = false;           // never together with a collision
  DeadlockReason deadlock_reason = DeadlockReason::kNone;
  double max_stopped_time = 0.0;  // s, longest unresolved stop
  Termination termination = Termination::kTimeLimit;
  // The interaction: the first state whose box enters the conflict lane's
  // corridor (adjacent merge: the target lane), and the contested agent, the
  // one the ego collided with, else the nearest agent upstream of its box
  // centre along that lane at the task instant (the one it went in front
  // of), with its cooperativeness then.
  double entry_time = 0.0;            // s (NaN: never entered)
  std::int32_t contested_agent = -1;  // id (-1: never entered, or nobody upstream)
  double contested_coop = 0.0;        // c (NaN: no contested agent)
};

Metrics compute_metrics(const Scenario& scenario, const EpisodeLog& log,
                        const MetricOptions& options = MetricOptions());

// The ego's mean speed over the log's states and its rear axle's path length.
void ego_motion(const EpisodeLog& log, double* mean_velocity, double* travelled_distance);

// Mean and (population) standard deviation; NaN entries are skipped.
struct MeanStd {
  double mean = 0.0;
  double std = 0.0;
  int count = 0;
};
MeanStd mean_std(const std::vector<double>& values);

struct MetricSummary {
  int runs = 0;
  MeanStd mean_velocity, task_time, gap_after_merge, travelled_distance;
  double success_rate = 0.0;  // merge rate / turn rate
  double collision_rate = 0.0;
  double deadlock_rate = 0.0;
};
MetricSummary summarize(const std::vector<Metrics>& runs);

// True when the ego did its task (merged, or cleared the turn) and never
// collided, while agent `agent_id` was still behind it: merges,
// the agent's centre behind the ego's along the target lane at the merge
// instant; left turn, the agent's front not yet at the conflict point when the
// ego cleared it. The "yield outcome" of the counterfactual replay.
bool went_first(const Scenario& scenario, const EpisodeLog& log, std::int32_t agent_id);

// Cooperativeness of agent index i at step k (interventions applied).
double coop_at(const EpisodeLog& log, int i, int k);

std::string_view to_string(DeadlockReason r);

}  // namespace aimppi::sim
