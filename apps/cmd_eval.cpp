// `aimppi eval`: the paper's evaluation. Every scenario's standard run set x
// every method, episodes in parallel over worker threads (each episode's
// planner on one thread), one JSON line per finished run appended to
// OUT/runs.jsonl (so an interrupted evaluation resumes where it stopped),
// per-scenario tables in the paper's format, mean (std), with 95 % intervals
// and paired tests against Ours (eval_stats.hpp), in OUT/tables.md and
// OUT/summary.json.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/metrics.hpp"
#include "aimppi/sim/planner_controller.hpp"
#include "commands.hpp"
#include "eval_records.hpp"
#include "eval_run.hpp"
#include "eval_stats.hpp"
#include "eval_tables.hpp"
#include "metrics_json.hpp"
#include "planner_args.hpp"

namespace aimppi::cli {

namespace {

namespace fs = std::filesystem;

const char* kEvalHelp = R"(usage: aimppi eval --out DIR [options]

Runs every scenario's run set with every method on the same seeds, episodes
in parallel, and writes per-scenario tables in the paper's format with 95 %
intervals (Wilson for rates, bootstrap for means) and paired tests of Ours
against each method (McNemar, Wilcoxon, Holm; docs/evaluation.md).
  --out DIR          output folder: runs.jsonl (one record per run), eval.json
                     (the settings), tables.md, summary.json, logs/ (.npz);
                     an existing folder with the same settings is resumed;
                     a drawn one asked for more --runs grows (its runs kept)
  --scenarios LIST   default adjacent-merge,onramp-merge,left-turn
  --methods LIST     default ours,b1,b2,b3,b4 (also: tracking)
  --set NAME         sweep (default): the standard set, seeds BASE + i, every
                     agent's cooperativeness c_i = 1 - i/(runs-1); drawn: seeds
                     BASE + i, every agent's c drawn on its own from the
                     config's range (default U[0, 1])
  --runs N           runs per scenario (default 20 sweep, 100 drawn)
  --base-seed N      first seed (default 1000 sweep, 3000 drawn: the reported
                     sets; tuning used other seeds, see docs/evaluation.md)
  --config-dir DIR   scenario overrides: DIR/<scenario>.json when present
                     (default: scenarios/eval of the source tree)
  --jobs N           episodes at a time (default: all cores)
  --no-logs          do not keep the episode logs
  --no-shadow        do not run the unconditioned (b1) shadow beside ours
  planner options    as `aimppi run` (below); --threads sets the planner
                     threads per episode (default 1); eval.json records the
                     ones that make two evaluations differ
  --json             print summary.json instead of the tables
)";

std::string format_duration(double seconds) {
  const int s = static_cast<int>(seconds + 0.5);
  std::ostringstream o;
  if (s >= 3600) o << s / 3600 << "h";
  if (s >= 60) o << (s / 60) % 60 << "m";
  o << s % 60 << "s";
  return o.str();
}

// Runs the tasks on e.jobs workers, appending each record to runs.jsonl as
// it finishes; returns how many failed.
int run_tasks(const std::vector<const Task*>& todo, const EvalSetup& e, const TaskRunner& runner,
              const fs::path& records_file) {
  // Workers take tasks in order; records are appended (and flushed) as runs
  // finish, so the file order depends on timing but its content does not.
  // A line cut by an interruption has no newline: end it, so that the next
  // record starts a line of its own.
  bool needs_newline = false;
  {
    std::ifstream in(records_file, std::ios::binary | std::ios::ate);
    if (in && in.tellg() > 0) {
      in.seekg(-1, std::ios::end);
      needs_newline = in.get() != '\n';
    }
  }
  std::ofstream records(records_file, std::ios::app);
  if (needs_newline) records << "\n";
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  std::size_t finished = 0;
  int failures = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto worker = [&]() {
    for (std::size_t i = next++; i < todo.size(); i = next++) {
      const Task& t = *todo[i];
      const nlohmann::json rec = runner(t);
      const bool failed = rec.contains("error");
      std::lock_guard<std::mutex> lock(mutex);
      records << rec.dump() << "\n" << std::flush;
      ++finished;
      failures += failed;
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double eta =
          elapsed / static_cast<double>(finished) * static_cast<double>(todo.size() - finished);
      std::cerr << "[" << finished << "/" << todo.size() << "] " << t.scenario << " " << t.method
                << " run " << t.run << " (c=" << rec["coop"].get<double>() << ")"
                << (failed ? " FAILED: " + rec["error"].get<std::string>() : std::string())
                << "  elapsed " << format_duration(elapsed) << ", eta " << format_duration(eta)
                << "\n";
    }
  };
  std::vector<std::thread> pool;
  const int workers = std::min<int>(e.jobs, static_cast<int>(todo.size()));
  for (int w = 0; w < workers; ++w) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  return failures;
}

}  // namespace

int eval(const Args& args) {
  if (args.flag("help")) {
    std::cout << kEvalHelp << planner_options_help();
    return 0;
  }
  EvalSetup e = read_setup(args);
  make_tasks(args, e);
  const std::string id = settings_id(e.settings);
  return run_eval(args, e, [&](const Task& t) { return run_task(t, e, id); });
}

const char* eval_help() {
  return kEvalHelp;
}

int run_eval(const Args& args, const EvalSetup& e, const TaskRunner& runner) {
  const std::string id = settings_id(e.settings);
  const std::vector<const Task*> todo = pending_tasks(e, id, std::cerr);
  const fs::path records_file = e.out / "runs.jsonl";
  std::cerr << "aimppi eval: " << e.tasks.size() << " runs, " << (e.tasks.size() - todo.size())
            << " already in " << records_file.string() << ", " << todo.size() << " to run on "
            << std::min<int>(e.jobs, static_cast<int>(todo.size())) << " workers\n";
  const int failures = run_tasks(todo, e, runner, records_file);

  // Tables from every record of the folder (resumed ones included).
  std::string tables;
  const nlohmann::json summary = finish_eval(e, id, &tables);
  if (args.flag("json")) {
    std::cout << summary.dump(2) << "\n";
  } else {
    std::cout << tables;
  }
  if (failures > 0) {
    std::cerr << "aimppi eval: " << failures << " runs failed (see their records)\n";
    return 1;
  }
  return summary.value("complete", false) ? 0 : 1;
}

}  // namespace aimppi::cli
