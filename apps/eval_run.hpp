// The pieces of `aimppi eval` that the Python sweep (aimppi.sweep, through
// the module aimppi._core) shares with the command: the evaluation read
// from its command line, its tasks, one task run into its runs.jsonl
// record, the resume scan and the tables. The sweep runs the same tasks on
// Dask workers, so both write the same records for the same seeds.
// Thread-safety: run_task() may run concurrently on one const EvalSetup;
// the others are for one thread.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "aimppi/options.hpp"
#include "aimppi/sim/controller.hpp"
#include "aimppi/sim/episode.hpp"
#include "aimppi/sim/scenario.hpp"
#include "cli.hpp"

namespace aimppi::cli {

// One episode of the evaluation: run `run` of a scenario's set, one method.
struct Task {
  sim::ScenarioConfig config;
  std::string scenario;
  std::string method;
  int run = 0;
};

// Everything one evaluation is made of, read from the command line.
struct EvalSetup {
  std::filesystem::path out;
  std::vector<std::string> scenarios, methods;
  std::string set_name;
  bool drawn = false, keep_logs = true, shadow = true;
  int runs = 0, jobs = 1;
  std::uint64_t base_seed = 0;
  PlannerOptions base;      // shared by every method; the method varies per task
  nlohmann::json settings;  // what makes two evaluations the same (eval.json)
  std::vector<Task> tasks;
};

// The key of a record: scenario, method and seed (eval_records.hpp).
std::string task_key(const std::string& scenario, const std::string& method, std::uint64_t seed);

// A file's bytes ("" when it cannot be read).
std::string read_text(const std::filesystem::path& p);

// The evaluation of `aimppi eval`'s arguments (UsageError on bad ones),
// with its tasks and settings (make_tasks): `eval --help` lists them.
// `more_options` are further option names the caller reads itself.
EvalSetup read_setup(const Args& args, const std::vector<std::string>& more_options = {});
void make_tasks(const Args& args, EvalSetup& e);

// One episode and its record (metrics, step counts, timing; "error" when it
// could not run); `id` is settings_id(e.settings). Writes the episode's log
// under e.out/logs unless e.keep_logs is off.
nlohmann::json run_task(const Task& t, const EvalSetup& e, const std::string& id);

// The pieces of run_task, for worlds other than the own simulator (the
// SUMO bridge): the task's controller (Ours with its b1 shadow unless
// e.shadow is off), the record's header, the drawn set's mean c, and the
// episode's metrics, step counts and timing added to the record, with its
// log (extra_meta merged into the log's metadata) written unless
// e.keep_logs is off.
std::unique_ptr<sim::EgoController> make_controller(const Task& t, const EvalSetup& e);
nlohmann::json task_record(const Task& t, const std::string& id);
void set_drawn_coop(const sim::Scenario& scenario, const EvalSetup& e, nlohmann::json* rec);
Status add_episode(const Task& t, const EvalSetup& e, const sim::Scenario& scenario,
                   const sim::EpisodeLog& log, const nlohmann::json& extra_meta,
                   nlohmann::json* rec);

// The record of a task that could not run at all (the sweep's task raised):
// the task's fields and "error".
nlohmann::json failed_record(const Task& t, const std::string& id, const std::string& error);

// Creates the folder, checks that it holds the same settings (eval.json;
// a UsageError if not) and returns the tasks that have no valid record yet,
// in task order; notes on damaged records go to `log`.
std::vector<const Task*> pending_tasks(const EvalSetup& e, const std::string& id,
                                       std::ostream& log);

// Runs e's pending tasks with `runner` on e.jobs workers, appending the
// records to e.out/runs.jsonl as they finish (progress on stderr), then
// writes and prints the tables (cmd_eval.cpp); the exit status.
using TaskRunner = std::function<nlohmann::json(const Task&)>;
int run_eval(const Args& args, const EvalSetup& e, const TaskRunner& runner);
// `aimppi eval --help`'s text.
const char* eval_help();

// Tables from every record of the folder: writes summary.json and tables.md
// and returns the summary; *tables gets the tables' text.
nlohmann::json finish_eval(const EvalSetup& e, const std::string& id, std::string* tables);

}  // namespace aimppi::cli
