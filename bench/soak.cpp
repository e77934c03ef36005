// aimppi_soak: a long run of the planner at W-ref over a scene that moves,
// for memory, allocation and latency drift (docs/reliability.md).
//
// The world is a five-lane ring road (ego lane radius 120 m); the ego follows
// its lane in closed loop (the plan's first control through the bicycle
// model), its route a window of the lane ahead rebuilt every cycle; agents
// drive along the lanes at constant speeds, appear ahead and behind (the
// count follows 9 +- 5 over a 70 s period) and leave beyond 85 m. Reports
// per block of cycles the cycle time's p50/p99/max, the resident memory
// after the block, fallbacks, over-budget cycles and allocations made inside
// plan(); --check makes a failed invariant (an allocation after warm-up, a
// fallback, resident memory growing by more than 1 MiB from warm-up to end)
// the exit status. Timings are reported, never checked.
//
//   aimppi_soak [--cycles N] [--warmup N] [--block N] [--threads T]
//               [--budget-ms X] [--model FILE] [--json] [--check]
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "aimppi/aimppi.hpp"
#include "support/alloc_counter.hpp"

namespace {

using namespace aimppi;

constexpr int kLanes = 5, kEgoLane = 2;
constexpr double kEgoRadius = 120.0, kLaneWidth = 3.5, kDt = 0.1;

double lane_radius(int lane) {
  return kEgoRadius + (lane - kEgoLane) * kLaneWidth;
}

// A point of lane `lane` at polar angle a (counter-clockwise travel).
AgentPose on_lane(int lane, double a, double speed) {
  const double r = lane_radius(lane);
  return {r * std::cos(a), r * std::sin(a), a + M_PI / 2, speed};
}

struct Options {
  int cycles = 10000, warmup = 200, block = 1000, threads = 0;
  double budget_ms = 0.0;
  std::string model = std::string(AIMPPI_SOURCE_DIR) + "/models/garpm.safetensors";
  bool json = false, check = false;
};

struct Mover {
  int lane = 0;
  double angle = 0.0, speed = 0.0;
};

class World {
 public:
  explicit World(std::uint64_t seed) : rng_(seed) {
    for (int l = 0; l < kLanes; ++l) {
      Lane lane;
      lane.id = l + 1;
      const double r = lane_radius(l);
      const int n = static_cast<int>(2 * M_PI * r / 2.0);
      for (int i = 0; i <= n; ++i) {
        const double a = 2 * M_PI * i / n;
        lane.centerline.push_back({r * std::cos(a), r * std::sin(a)});
      }
      map_.lanes.push_back(lane);
    }
    scene.map = &map_;
    scene.ego = {kEgoRadius, 0.0, M_PI / 2, 7.0, 0.0};
    scene.route.target_speed = 8.0;
    update_route();
  }

  // The scene's agents change: leave beyond 85 m or above the target count
  // (farthest first), appear (one per cycle) below it.
  void update_agents(int cycle) {
    const int target = 9 + static_cast<int>(std::lround(5.0 * std::sin(2 * M_PI * cycle / 700.0)));
    const double ego_a = ego_angle();
    auto gap = [&](const Mover& m) {
      return std::remainder(m.angle - ego_a, 2 * M_PI) * kEgoRadius;
    };
    for (std::size_t i = 0; i < movers_.size();) {
      if (std::fabs(gap(movers_[i])) > 85.0) {
        erase(i);
      } else {
        ++i;
      }
    }
    while (static_cast<int>(movers_.size()) > target) {
      std::size_t far = 0;
      for (std::size_t i = 1; i < movers_.size(); ++i) {
        if (std::fabs(gap(movers_[i])) > std::fabs(gap(movers_[far]))) far = i;
      }
      erase(far);
    }
    if (static_cast<int>(movers_.size()) < target) spawn(ego_a);
  }

  void step(const VehicleParams& v, const Control& u) {
    scene.ego_history.push_back(scene.ego);
    if (scene.ego_history.size() > 10) scene.ego_history.erase(scene.ego_history.begin());
    scene.ego = step_bicycle(v, scene.ego, u, kDt);
    for (std::size_t i = 0; i < movers_.size(); ++i) {
      Mover& m = movers_[i];
      m.angle += m.speed * kDt / lane_radius(m.lane);
      auto& h = scene.agents[i].history;
      h.erase(h.begin());
      h.push_back(on_lane(m.lane, m.angle, m.speed));
    }
    scene.time += kDt;
    update_route();
  }

  double ego_angle() const { return std::atan2(scene.ego.y, scene.ego.x); }
  int agents() const { return static_cast<int>(movers_.size()); }

  Scene scene;

 private:
  void update_route() {
    scene.route.path.clear();
    const double a0 = ego_angle();
    for (double s = -20.0; s <= 250.0; s += 2.0) {
      const double a = a0 + s / kEgoRadius;
      scene.route.path.push_back({kEgoRadius * std::cos(a), kEgoRadius * std::sin(a)});
    }
  }

  void spawn(double ego_a) {
    std::uniform_real_distribution<double> offset(-70.0, 70.0), speed(6.0, 10.0);
    std::uniform_int_distribution<int> lane(0, kLanes - 1);
    for (int attempt = 0; attempt < 8; ++attempt) {
      Mover m{lane(rng_), 0.0, speed(rng_)};
      double s = offset(rng_);
      if (m.lane == kEgoLane) {
        if (s < 25.0) continue;  // never behind the ego (agents do not brake for it)
        m.speed = std::max(m.speed, 7.5);
      }
      m.angle = ego_a + s / kEgoRadius;
      bool clear = true;
      for (const Mover& o : movers_) {
        clear =
            clear && !(o.lane == m.lane &&
                       std::fabs(std::remainder(o.angle - m.angle, 2 * M_PI)) * kEgoRadius < 12.0);
      }
      if (!clear) continue;
      AgentTrack t;
      t.id = next_id_++;
      for (int k = 19; k >= 0; --k) {
        t.history.push_back(
            on_lane(m.lane, m.angle - m.speed * kDt * k / lane_radius(m.lane), m.speed));
      }
      movers_.push_back(m);
      scene.agents.push_back(std::move(t));
      return;
    }
  }

  void erase(std::size_t i) {
    movers_.erase(movers_.begin() + static_cast<long>(i));
    scene.agents.erase(scene.agents.begin() + static_cast<long>(i));
  }

  Map map_;
  std::vector<Mover> movers_;
  std::mt19937_64 rng_;
  int next_id_ = 1;
};

double resident_mib() {
  long pages = 0, resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1 << 20);
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))];
}

struct Block {
  int first = 0, cycles = 0, fallbacks = 0, over_budget = 0, flagged = 0, min_agents = 1 << 30,
      max_agents = 0;
  long allocations = 0;
  std::vector<double> ms;
  double rss_mib = 0.0;
};

bool parse(int argc, char** argv, Options* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (a == "--json") {
      o->json = true;
    } else if (a == "--check") {
      o->check = true;
    } else if ((a == "--cycles" || a == "--warmup" || a == "--block" || a == "--threads" ||
                a == "--budget-ms" || a == "--model") &&
               (v = value()) != nullptr) {
      if (a == "--model") {
        o->model = v;
        continue;
      }
      char* end = nullptr;
      const double x = std::strtod(v, &end);
      if (*end != '\0' || !std::isfinite(x) || x < 0) {
        std::fprintf(stderr, "aimppi_soak: %s = '%s': not a number >= 0\n", a.c_str(), v);
        return false;
      }
      if (a == "--cycles") o->cycles = static_cast<int>(x);
      if (a == "--warmup") o->warmup = static_cast<int>(x);
      if (a == "--block") o->block = std::max(1, static_cast<int>(x));
      if (a == "--threads") o->threads = static_cast<int>(x);
      if (a == "--budget-ms") o->budget_ms = x;
    } else {
      std::fprintf(stderr, "aimppi_soak: unknown or incomplete option %s\n", a.c_str());
      return false;
    }
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (!parse(argc, argv, &opt)) return 2;
  PlannerOptions po;  // W-ref (DESIGN.md section 6)
  po.method = Method::kOurs;
  po.prediction.model_path = opt.model;
  po.mppi.samples = 1024;
  po.prediction.clusters = 8;
  po.prediction.rollouts = 16;
  po.prediction.max_agents = 8;
  po.prediction.max_map_segments = 200;
  po.prediction.map_radius = 100.0;
  po.execution.threads = opt.threads;
  po.budget.cycle_ms = opt.budget_ms;
  Planner planner(po);
  if (!planner.setup_status()) {
    std::fprintf(stderr, "aimppi_soak: %s\n",
                 std::string(planner.setup_status().message()).c_str());
    return 2;
  }
  World world(15);
  std::vector<Block> blocks;
  double rss_warm = 0.0, rss_end = 0.0;
  long allocations_after_warmup = 0;
  int fallbacks = 0;
  std::string first_fallback;
  for (int c = 0; c < opt.cycles; ++c) {
    if (c % opt.block == 0) {
      blocks.emplace_back();
      blocks.back().first = c;
    }
    Block& b = blocks.back();
    world.update_agents(c);
    aimppi::testing::g_allocations = 0;
    aimppi::testing::g_counting = true;
    const Plan& p = planner.plan(world.scene);
    aimppi::testing::g_counting = false;
    const long allocs = aimppi::testing::g_allocations.load();
    ++b.cycles;
    b.ms.push_back(p.diagnostics.times.total_ms);
    b.allocations += allocs;
    b.min_agents = std::min(b.min_agents, world.agents());
    b.max_agents = std::max(b.max_agents, world.agents());
    if (!p.usable()) {
      ++b.fallbacks;
      if (fallbacks++ == 0) first_fallback = std::string(p.status.message());
    }
    if (opt.budget_ms > 0 && p.diagnostics.times.total_ms > opt.budget_ms) ++b.over_budget;
    if (p.over_budget) ++b.flagged;
    if (c >= opt.warmup) allocations_after_warmup += allocs;
    world.step(po.vehicle, p.controls[0]);
    if (c + 1 == opt.warmup) rss_warm = resident_mib();
    if (c + 1 == opt.cycles || (c + 1) % opt.block == 0) b.rss_mib = resident_mib();
  }
  rss_end = resident_mib();
  if (opt.warmup >= opt.cycles) rss_warm = rss_end;

  std::vector<double> all;
  int over = 0, flagged = 0;
  for (const Block& b : blocks) {
    all.insert(all.end(), b.ms.begin(), b.ms.end());
    over += b.over_budget;
    flagged += b.flagged;
  }
  const bool ok = allocations_after_warmup == 0 && fallbacks == 0 && rss_end - rss_warm <= 1.0 &&
                  flagged == over;
  if (opt.json) {
    std::printf(
        "{\"cycles\": %d, \"warmup\": %d, \"threads\": %d, \"budget_ms\": %g, "
        "\"kernel_isa\": \"%s\", \"counting_allocations\": %s, \"p50_ms\": %.3f, "
        "\"p99_ms\": %.3f, \"max_ms\": %.3f, \"rss_warm_mib\": %.2f, \"rss_end_mib\": %.2f, "
        "\"allocations_after_warmup\": %ld, \"fallbacks\": %d, \"over_budget\": %d, "
        "\"flagged_over_budget\": %d, \"blocks\": [",
        opt.cycles, opt.warmup, opt.threads, opt.budget_ms, planner.kernel_isa(),
        AIMPPI_COUNTING ? "true" : "false", percentile(all, 0.5), percentile(all, 0.99),
        percentile(all, 1.0), rss_warm, rss_end, allocations_after_warmup, fallbacks, over,
        flagged);
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      const Block& b = blocks[i];
      std::printf(
          "%s{\"first\": %d, \"cycles\": %d, \"p50_ms\": %.3f, \"p99_ms\": %.3f, "
          "\"max_ms\": %.3f, \"rss_mib\": %.2f, \"allocations\": %ld, \"fallbacks\": %d, "
          "\"over_budget\": %d, \"agents\": [%d, %d]}",
          i ? ", " : "", b.first, b.cycles, percentile(b.ms, 0.5), percentile(b.ms, 0.99),
          percentile(b.ms, 1.0), b.rss_mib, b.allocations, b.fallbacks, b.over_budget, b.min_agents,
          b.max_agents);
    }
    std::printf("]}\n");
  } else {
    std::printf("soak: W-ref, %d cycles (warm-up %d), threads %d, budget %g ms, kernels %s\n",
                opt.cycles, opt.warmup, opt.threads, opt.budget_ms, planner.kernel_isa());
    std::printf(
        "  cycles       p50 ms   p99 ms   max ms   RSS MiB  allocs  fallback  over  agents\n");
    for (const Block& b : blocks) {
      std::printf("  %5d-%-5d %8.2f %8.2f %8.2f %9.2f %7ld %9d %5d  %d-%d\n", b.first,
                  b.first + b.cycles - 1, percentile(b.ms, 0.5), percentile(b.ms, 0.99),
                  percentile(b.ms, 1.0), b.rss_mib, b.allocations, b.fallbacks, b.over_budget,
                  b.min_agents, b.max_agents);
    }
    std::printf(
        "  all: p50 %.2f ms, p99 %.2f ms; RSS %.2f MiB after warm-up, %.2f MiB at the end "
        "(%+.2f); %ld allocations after warm-up; %d fallbacks; %d of %d over-budget cycles "
        "flagged\n",
        percentile(all, 0.5), percentile(all, 0.99), rss_warm, rss_end, rss_end - rss_warm,
        allocations_after_warmup, fallbacks, flagged, over);
  }
  if (fallbacks > 0)
    std::fprintf(stderr, "aimppi_soak: first fallback: %s\n", first_fallback.c_str());
  if (opt.check && !ok) {
    std::fprintf(stderr, "aimppi_soak: check failed (allocations, fallback, memory or flags)\n");
    return 1;
  }
  return 0;
}
