// Training data generation: thousands of seeded episodes across the three
// scenario families with randomised geometry, density, speeds,
// cooperativeness and ego policies, split train/validation/test by seed.
//
// Output (documented in docs/simulator.md):
//   DIR/{train,val,test}/ep_NNNNNNN.npz   one episode each (see episode.hpp)
//   DIR/manifest.csv                       one line per episode, index order
//   DIR/dataset.json                       options and counts
// The files depend only on (seed, episodes, the mix): the same bytes whatever
// the thread count.
//
// Thread-safety: generate_dataset() runs its own oneTBB arena; the progress
// callback is invoked under a lock (never concurrently).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "aimppi/sim/controller.hpp"
#include "aimppi/sim/scenario.hpp"
#include "aimppi/status.hpp"

namespace aimppi::sim {

struct DataGenOptions {
  std::string out_dir;  // created if missing
  int episodes = 3000;  // 1..10,000,000
  // Index of the first episode: a shard of a bigger set holds the episodes
  // first_index .. first_index + episodes - 1 of it, the same files as the
  // whole set's (names and seeds follow the index). [0, 10,000,000 - episodes]
  int first_index = 0;
  std::uint64_t seed = 1;
  int threads = 0;                   // 0: all cores
  double validation_fraction = 0.1;  // [0, 0.5]
  double test_fraction = 0.1;        // [0, 0.5]
  // Policy mix (relative weights, >= 0, sum > 0). The agent-independent
  // policies (random, lane-follow) dominate on purpose: the predictor must
  // learn how agents react to the ego, not the reverse.
  double weight_random = 0.5;
  double weight_probe = 0.2;
  double weight_lane_follow = 0.1;
  double weight_gap_accept = 0.12;
  double weight_wait = 0.08;
  Status validate() const;
};

// One episode of the data set, drawn from (dataset seed, index) alone.
struct EpisodeSpec {
  int index = 0;
  std::uint64_t seed = 0;  // the episode seed (scenario and policy)
  ScenarioConfig config;
  PolicyKind policy = PolicyKind::kRandom;
  PolicyOptions policy_options;
  std::string split;  // "train", "val" or "test"
};
EpisodeSpec draw_episode_spec(const DataGenOptions& options, int index);

struct DataGenSummary {
  int episodes = 0;
  int train = 0, val = 0, test = 0;
  int per_scenario[3] = {0, 0, 0};
  int per_policy[5] = {0, 0, 0, 0, 0};  // PolicyKind order
  int independent = 0;                  // episodes with an agent-independent ego
  int task_done = 0, collisions = 0, deadlocks = 0;
  long long steps = 0;   // recorded states over all episodes
  long long bytes = 0;   // episode files
  double seconds = 0.0;  // wall time
};

// progress(done, total) after each finished episode.
Status generate_dataset(const DataGenOptions& options,
                        const std::function<void(int, int)>& progress, DataGenSummary* summary);

}  // namespace aimppi::sim
