// `aimppi gen-data --out DIR --episodes N`: a training data set from the
// simulator (format in docs/simulator.md), progress on standard error.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "aimppi/sim/datagen.hpp"
#include "commands.hpp"

namespace aimppi::cli {

namespace {
const char* kGenDataHelp = R"(usage: aimppi gen-data --out DIR [options]

Writes a training data set of simulator episodes (docs/simulator.md): the
three scenario families with randomised geometry, density, speeds,
cooperativeness and ego policies, split train/val/test by seed.
  --out DIR         output folder (created)
  --episodes N      number of episodes (default 3000)
  --first-index I   the episodes I .. I + N - 1 of the set (a shard; default 0):
                    the same files as those of the whole set
  --seed S          data set seed (default 1)
  --threads T       worker threads (default 0: all cores); the files do not
                    depend on it
  --quiet           no progress on standard error
  --json            one JSON object on standard output
)";
}  // namespace

int gen_data(const Args& args) {
  if (args.flag("help")) {
    std::cout << kGenDataHelp;
    return 0;
  }
  args.reject_unknown(
      {"out", "episodes", "first-index", "seed", "threads", "json", "quiet", "help"});
  sim::DataGenOptions o;
  o.out_dir = args.get_string("out", "");
  if (o.out_dir.empty()) throw UsageError{"--out DIR is required"};
  o.episodes = static_cast<int>(args.get_int("episodes", o.episodes, 1, 10000000));
  o.seed = static_cast<std::uint64_t>(args.get_int("seed", 1, 0, 1LL << 62));
  o.first_index = static_cast<int>(args.get_int("first-index", 0, 0, 10000000));
  o.threads = static_cast<int>(args.get_int("threads", 0, 0, 1024));
  const bool quiet = args.flag("quiet");

  const auto t0 = std::chrono::steady_clock::now();
  double last_print = -1.0;
  const auto progress = [&](int done, int total) {
    if (quiet) return;
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (done != total && t - last_print < 0.5) return;
    last_print = t;
    std::fprintf(stderr, "\rgen-data: %d/%d episodes (%.0f%%), %.1f episodes/s", done, total,
                 100.0 * done / total, t > 0 ? done / t : 0.0);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
  sim::DataGenSummary s;
  if (Status st = sim::generate_dataset(o, progress, &s); !st) {
    std::cerr << "aimppi gen-data: " << st.message() << "\n";
    return 1;
  }
  const double eps = s.seconds > 0 ? s.episodes / s.seconds : 0.0;
  nlohmann::json j = {{"out", o.out_dir},
                      {"episodes", s.episodes},
                      {"seed", o.seed},
                      {"splits", {{"train", s.train}, {"val", s.val}, {"test", s.test}}},
                      {"scenarios",
                       {{"adjacent-merge", s.per_scenario[0]},
                        {"onramp-merge", s.per_scenario[1]},
                        {"left-turn", s.per_scenario[2]}}},
                      {"policies",
                       {{"lane-follow", s.per_policy[0]},
                        {"gap-accept", s.per_policy[1]},
                        {"probe", s.per_policy[2]},
                        {"wait", s.per_policy[3]},
                        {"random", s.per_policy[4]}}},
                      {"agent_independent_episodes", s.independent},
                      {"task_done", s.task_done},
                      {"collisions", s.collisions},
                      {"deadlocks", s.deadlocks},
                      {"steps", s.steps},
                      {"bytes", s.bytes},
                      {"seconds", s.seconds},
                      {"episodes_per_second", eps}};
  std::ostringstream t;
  t.setf(std::ios::fixed);
  t.precision(1);
  t << "wrote " << s.episodes << " episodes to " << o.out_dir << " (train " << s.train << ", val "
    << s.val << ", test " << s.test << ")\n"
    << "  scenarios   adjacent-merge " << s.per_scenario[0] << ", onramp-merge "
    << s.per_scenario[1] << ", left-turn " << s.per_scenario[2] << "\n"
    << "  policies    random " << s.per_policy[4] << ", probe " << s.per_policy[2]
    << ", lane-follow " << s.per_policy[0] << ", gap-accept " << s.per_policy[1] << ", wait "
    << s.per_policy[3] << " (agent-independent " << s.independent << ")\n"
    << "  outcomes    task done " << s.task_done << ", collisions " << s.collisions
    << ", deadlocks " << s.deadlocks << "\n"
    << "  size        " << s.steps << " steps, " << (s.bytes / 1048576.0) << " MiB\n"
    << "  time        " << s.seconds << " s, " << eps << " episodes/s\n";
  emit(args, j, t.str());
  return 0;
}

}  // namespace aimppi::cli
