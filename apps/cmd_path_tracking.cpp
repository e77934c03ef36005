// `aimppi run` with the default scenario: a closed-loop path-tracking demo of
// the MPPI core. The plant is the library's own kinematic bicycle; the ego
// starts 2 m beside a route made of a straight, a 90-degree curve and a
// straight, and must converge onto it and follow it at the target speed.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "commands.hpp"
#include "planner_args.hpp"

namespace aimppi::cli {

namespace {

std::vector<Point2> demo_route() {
  std::vector<Point2> pts;
  for (double x = -10.0; x <= 40.0; x += 2.0) pts.push_back({x, 0.0});
  const double r = 30.0;  // left curve centred at (40, 30)
  for (int i = 1; i <= 30; ++i) {
    const double a = -M_PI / 2 + (M_PI / 2) * i / 30.0;
    pts.push_back({40.0 + r * std::cos(a), r + r * std::sin(a)});
  }
  for (double y = 32.0; y <= 150.0; y += 2.0) pts.push_back({70.0, y});
  return pts;
}

// Unsigned distance from p to the polyline.
double distance_to(const std::vector<Point2>& pts, double x, double y) {
  double best = INFINITY;
  for (std::size_t j = 0; j + 1 < pts.size(); ++j) {
    const double dx = pts[j + 1].x - pts[j].x, dy = pts[j + 1].y - pts[j].y;
    const double l2 = dx * dx + dy * dy;
    const double t = std::clamp(((x - pts[j].x) * dx + (y - pts[j].y) * dy) / l2, 0.0, 1.0);
    best = std::min(best, std::hypot(pts[j].x + t * dx - x, pts[j].y + t * dy - y));
  }
  return best;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}

const char* kRunHelp = R"(usage: aimppi run [--scenario path-tracking] [options]
       aimppi run --scenario adjacent-merge|onramp-merge|left-turn [options]

The first form (the default) is the path-tracking demo of the MPPI core: the
ego starts beside a route (a straight, a 90-degree curve, a straight) and
must converge onto it and follow it at the target speed.
  --seed N          planner seed (default 1)
  --duration S      simulated seconds (default 20)
  --offset M        initial lateral offset (default 2 m)
  --speed V         target speed (default 8 m/s)
  --plot FILE       write a PNG of the episode
  --json            one JSON object on standard output

The second form runs one closed-loop simulator episode; its options
(--policy, --method, --seed, --coop, --config, ...) are listed by
  aimppi run --scenario NAME --help
)";

}  // namespace

int run_path_tracking(const Args& args) {
  if (args.flag("help")) {
    std::cout << kRunHelp << planner_options_help();
    return 0;
  }
  std::vector<std::string> known = {"scenario", "seed",   "plot", "json",
                                    "duration", "offset", "speed"};
  known.insert(known.end(), planner_option_names().begin(), planner_option_names().end());
  args.reject_unknown(known);
  // Path tracking unless --method says otherwise; --seed is the planner's.
  PlannerOptions opt = planner_options(args, "tracking");
  if (args.has("seed") && args.has("mppi.seed"))
    throw UsageError{"--seed and --mppi.seed: choose one"};
  if (!args.has("mppi.seed")) {
    opt.mppi.seed = static_cast<std::uint64_t>(args.get_int("seed", 1, 0, 1LL << 62));
  }
  const double duration = args.get_double("duration", 20.0, 0.1, 600.0);
  const double offset = args.get_double("offset", 2.0, -10.0, 10.0);
  const double target_speed = args.get_double("speed", 8.0, 0.0, 30.0);
  const std::string plot = args.get_string("plot", "");

  Planner planner(opt);
  if (!planner.setup_status()) {
    throw UsageError{std::string(planner.setup_status().message())};
  }
  Scene scene;
  scene.route.path = demo_route();
  scene.route.target_speed = target_speed;
  scene.ego = {0.0, -offset, 0.0, 5.0, 0.0};

  const double dt = opt.mppi.dt;
  const int cycles = static_cast<int>(std::lround(duration / dt));
  std::vector<double> cycle_ms, lateral;
  std::vector<EgoState> states{scene.ego};
  double converged_at = -1.0, max_after = 0.0, speed_sum = 0.0;
  int fallbacks = 0;
  for (int c = 0; c < cycles; ++c) {
    scene.time = c * dt;
    const Plan& plan = planner.plan(scene);
    cycle_ms.push_back(plan.diagnostics.times.total_ms);
    if (!plan.usable()) ++fallbacks;
    scene.ego = step_bicycle(opt.vehicle, scene.ego, plan.controls[0], dt);
    states.push_back(scene.ego);
    const double lat = distance_to(scene.route.path, scene.ego.x, scene.ego.y);
    lateral.push_back(lat);
    speed_sum += scene.ego.speed;
  }
  // Converged: the first time after which the error stays below 0.2 m.
  for (int i = static_cast<int>(lateral.size()) - 1; i >= 0; --i) {
    if (lateral[i] >= 0.2) {
      converged_at = (i + 1 < static_cast<int>(lateral.size())) ? (i + 1) * dt : -1.0;
      break;
    }
    if (i == 0) converged_at = 0.0;
  }
  if (converged_at >= 0.0) {
    for (std::size_t i = static_cast<std::size_t>(converged_at / dt); i < lateral.size(); ++i)
      max_after = std::max(max_after, lateral[i]);
  }
  const double mean_speed = cycles > 0 ? speed_sum / cycles : 0.0;

  nlohmann::json j;
  j["scenario"] = "path-tracking";
  j["kernel_isa"] = planner.kernel_isa();
  j["cycles"] = cycles;
  j["fallback_cycles"] = fallbacks;
  j["initial_offset_m"] = offset;
  j["converged_within_0_2m_at_s"] = converged_at;
  j["max_error_after_convergence_m"] = max_after;
  j["final_error_m"] = lateral.empty() ? 0.0 : lateral.back();
  j["mean_speed_mps"] = mean_speed;
  j["target_speed_mps"] = target_speed;
  j["cycle_ms_median"] = percentile(cycle_ms, 0.5);
  j["cycle_ms_p99"] = percentile(cycle_ms, 0.99);

  std::ostringstream text;
  text << "path-tracking demo (MPPI core, " << opt.mppi.samples << " samples x " << opt.mppi.steps
       << " steps, kernels " << planner.kernel_isa() << ")\n"
       << "  cycles                    " << cycles << " (" << fallbacks << " fallback)\n"
       << "  initial lateral offset    " << offset << " m\n"
       << "  within 0.2 m of the path  "
       << (converged_at >= 0 ? std::to_string(converged_at) + " s" : std::string("never")) << "\n"
       << "  max error after that      " << max_after << " m\n"
       << "  mean speed                " << mean_speed << " m/s (target " << target_speed << ")\n"
       << "  cycle time median / p99   " << percentile(cycle_ms, 0.5) << " / "
       << percentile(cycle_ms, 0.99) << " ms\n";

  if (!plot.empty()) {
    const std::string log = plot + ".json";
    nlohmann::json lj;
    for (const auto& p : scene.route.path) lj["route"].push_back({p.x, p.y});
    for (std::size_t i = 0; i < states.size(); ++i) {
      const auto& s = states[i];
      lj["trajectory"].push_back({i * dt, s.x, s.y, s.heading, s.speed});
    }
    std::ofstream(log) << lj.dump();
    const int rc = run_python_module("aimppi.tools.plot_tracking", {log, plot});
    if (rc != 0) {
      std::cerr << "aimppi run: plotting failed (exit " << rc << ")\n";
      return 1;
    }
    j["plot"] = plot;
    text << "  plot                      " << plot << "\n";
  }
  emit(args, j, text.str());
  return 0;
}

}  // namespace aimppi::cli
