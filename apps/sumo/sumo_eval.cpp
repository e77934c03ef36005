// `aimppi sumo eval`: `aimppi eval`'s tasks, records and tables with every
// episode in SUMO. libsumo holds one simulation per process, so each episode
// runs in a child process (`aimppi sumo eval-task --task-index I` with the
// same arguments, which prints the task's record); e.jobs children at a time.
// A child that dies (SUMO crashing) leaves a failed record, not a dead run.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "aimppi/sim/sumo.hpp"
#include "eval_records.hpp"
#include "eval_run.hpp"
#include "planner_args.hpp"
#include "sumo/sumo_args.hpp"
#include "sumo/sumo_commands.hpp"

extern char** environ;

namespace aimppi::cli {

namespace {

namespace fs = std::filesystem;

const char* kSumoEvalHelp = R"(usage: aimppi sumo eval --out DIR [options]

`aimppi eval` with every episode in SUMO (docs/sumo.md): the same run sets,
methods, records (runs.jsonl, plus sumo_collision, sumo_collisions), tables
and paired tests, and resume. Each episode runs in a process of its own.
  --keep-files       keep each episode's network, routes and SUMO log
                     (DIR/sumo/<scenario>_<method>_<run>/; default: only
                     those of failed episodes)
The options of aimppi eval, then the SUMO and planner options:

)";

std::vector<std::string> more_options() {
  std::vector<std::string> names = sumo_option_names();
  names.insert(names.end(), {"keep-files", "task-index"});
  return names;
}

EvalSetup sumo_setup(const Args& args, sim::sumo::SumoOptions* so) {
  EvalSetup e = read_setup(args, more_options());
  make_tasks(args, e);
  *so = sumo_options(args);
  e.settings["world"] = {{"sumo", sumo_options_json(*so)}};
  return e;
}

nlohmann::json sumo_task(const Task& t, const EvalSetup& e, const std::string& id,
                         sim::sumo::SumoOptions so, bool keep_files) {
  const auto start = std::chrono::steady_clock::now();
  nlohmann::json rec = task_record(t, id);
  std::unique_ptr<sim::EgoController> controller = make_controller(t, e);
  sim::Scenario scenario;
  Status s = sim::build_scenario(t.config, &scenario);
  if (s) set_drawn_coop(scenario, e, &rec);
  const fs::path work =
      e.out / "sumo" / (t.scenario + "_" + t.method + "_" + std::to_string(t.run));
  so.work_dir = work.string();
  sim::sumo::SumoEpisode ep;
  if (s)
    s = sim::sumo::run_scenario(scenario, *controller, sim::RunOptions(), so, t.config.seed, &ep);
  const nlohmann::json sumo = {{"sumo_collision", ep.sumo_collision_step >= 0},
                               {"sumo_collisions", ep.sumo_collisions},
                               {"sumo_collision_with", ep.sumo_collision_with}};
  rec.update(sumo);
  if (ep.log.num_steps > 0) {
    // Also a run that stopped early keeps its log (the metadata says why).
    nlohmann::json meta = sumo;
    meta["world"] = "sumo";
    if (!s) meta["error"] = std::string(s.message());
    const Status w = add_episode(t, e, ep.scenario, ep.log, meta, &rec);
    if (s) s = w;
  }
  if (!s) rec["error"] = std::string(s.message());
  std::error_code ec;
  if (s && !keep_files) fs::remove_all(work, ec);
  rec["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return rec;
}

// An episode's process that runs longer than this is killed (an episode
// takes seconds to a minute).
constexpr int kTaskTimeoutS = 900;

// Reads the child's stdout until it closes or the deadline passes.
bool read_until(int fd, std::chrono::steady_clock::time_point deadline, std::string* out) {
  char buf[4096];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    const int r = poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return true;
    if (r == 0) continue;
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return true;
    out->append(buf, static_cast<std::size_t>(n));
  }
}

// Runs `aimppi sumo eval-task --task-index I ARGS` and returns its record.
nlohmann::json spawn_task(const Task& t, std::size_t index, const std::vector<std::string>& raw,
                          const std::string& id) {
  std::vector<std::string> argv = {"aimppi", "sumo", "eval-task", "--task-index",
                                   std::to_string(index)};
  argv.insert(argv.end(), raw.begin(), raw.end());
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  // Close-on-exec, so that no other worker's child holds this pipe open.
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    return failed_record(t, id, std::string("pipe: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
  // Nothing else of the parent's (runs.jsonl) reaches the child.
  posix_spawn_file_actions_addclosefrom_np(&actions, 3);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, "/proc/self/exe", &actions, nullptr, cargv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    return failed_record(t, id,
                         std::string("cannot start the episode's process: ") + std::strerror(rc));
  }
  std::string out;
  const bool in_time = read_until(
      fds[0], std::chrono::steady_clock::now() + std::chrono::seconds(kTaskTimeoutS), &out);
  close(fds[0]);
  if (!in_time) kill(pid, SIGKILL);
  int wstatus = 0;
  while (waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  if (!in_time) {
    return failed_record(
        t, id,
        "the episode's process ran past " + std::to_string(kTaskTimeoutS) + " s and was killed");
  }
  // The record is the last line that is this task's record.
  std::istringstream lines(out);
  nlohmann::json rec;
  for (std::string line; std::getline(lines, line);) {
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object() && j.value("scenario", "") == t.scenario &&
        j.value("method", "") == t.method && j.value("run", -1) == t.run && j.contains("coop") &&
        j["coop"].is_number()) {
      rec = std::move(j);
    }
  }
  if (rec.is_object()) return rec;
  const std::string why =
      WIFSIGNALED(wstatus)
          ? "the episode's process died of signal " + std::to_string(WTERMSIG(wstatus))
          : "the episode's process gave no record (exit status " +
                std::to_string(WEXITSTATUS(wstatus)) + ")";
  return failed_record(t, id, why);
}

}  // namespace

int sumo_eval(const Args& args, const std::vector<std::string>& raw) {
  if (args.flag("help")) {
    std::cout << kSumoEvalHelp << eval_help() << "\n"
              << sumo_options_help() << planner_options_help();
    return 0;
  }
  sim::sumo::SumoOptions so;
  const EvalSetup e = sumo_setup(args, &so);
  if (args.has("task-index")) throw UsageError{"--task-index is for eval-task"};
  const std::string id = settings_id(e.settings);
  return run_eval(args, e, [&](const Task& t) {
    return spawn_task(t, static_cast<std::size_t>(&t - e.tasks.data()), raw, id);
  });
}

int sumo_eval_task(const Args& args) {
  sim::sumo::SumoOptions so;
  const EvalSetup e = sumo_setup(args, &so);
  const auto i = static_cast<std::size_t>(
      args.get_int("task-index", 0, 0, static_cast<long long>(e.tasks.size()) - 1));
  const nlohmann::json rec =
      sumo_task(e.tasks[i], e, settings_id(e.settings), so, args.flag("keep-files"));
  std::cout << rec.dump() << "\n";
  return rec.contains("error") ? 1 : 0;
}

}  // namespace aimppi::cli
