// libFuzzer entry point of the planner's scene input: a Scene decoded from
// the bytes (ego state, ego history, route, agents, map; values drawn from
// ranges or from a set of hostile ones: NaN, infinities, 1e30, huge angles,
// duplicates, empty and degenerate sequences) is planned by one of four
// small planners (tracking, ours, b1, b3) over a tiny random predictor.
// Every plan must keep the documented invariants: T controls and T + 1
// states, all finite; fallback exactly when the status is an error other
// than budget_exceeded; a cycle of errors does not poison the next one.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "aimppi/aimppi.hpp"
#include "support/model_writer.hpp"

namespace {

using namespace aimppi;

// Reads the fuzzer's bytes as a stream of choices; past the end it reads 0.
class Source {
 public:
  Source(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  std::uint8_t byte() { return i_ < n_ ? p_[i_++] : 0; }
  int count(int max) { return byte() % (max + 1); }
  // A value in [lo, hi], or (1 in 16) a hostile one.
  double value(double lo, double hi) {
    const std::uint8_t sel = byte();
    if (sel < 16) {
      static const double kHostile[16] = {0.0,
                                          -0.0,
                                          NAN,
                                          INFINITY,
                                          -INFINITY,
                                          1e30,
                                          -1e30,
                                          1e-300,
                                          0.1 + 2 * M_PI * 1e6,
                                          -3.0 * M_PI,
                                          5e3,
                                          -5e3,
                                          1e9,
                                          std::nextafter(0.0, 1.0),
                                          -1.0,
                                          1.0};
      return kHostile[sel];
    }
    const double u = (byte() | (byte() << 8)) / 65535.0;
    return lo + (hi - lo) * u;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_, i_ = 0;
};

std::string tiny_model() {
  static const std::string path = [] {
    engine::ModelArch a = engine::test::small_arch(24);
    a.layers = 1;
    const auto bytes = engine::test::random_model_bytes(a, 7);
    std::string p = "/tmp/aimppi_fuzz_scene_" + std::to_string(::getpid()) + ".safetensors";
    if (std::FILE* f = std::fopen(p.c_str(), "wb")) {
      std::fwrite(bytes.data(), 1, bytes.size(), f);
      std::fclose(f);
    }
    return p;
  }();
  return path;
}

Planner& planner(int which) {
  static std::unique_ptr<Planner> planners[4];
  if (!planners[which]) {
    PlannerOptions o;
    o.mppi.samples = 32;
    o.mppi.steps = 10;
    o.execution.threads = 1;
    o.execution.chunk_samples = 16;
    o.execution.max_route_points = 512;
    const Method methods[4] = {Method::kTrackingOnly, Method::kOurs, Method::kPredictThenPlan,
                               Method::kUnimodal};
    o.method = methods[which];
    o.prediction.model_path = tiny_model();
    o.prediction.clusters = 2;
    o.prediction.rollouts = 2;
    o.prediction.max_agents = 4;
    o.prediction.max_map_segments = 32;
    planners[which] = std::make_unique<Planner>(o);
    if (!planners[which]->setup_status()) __builtin_trap();
  }
  return *planners[which];
}

EgoState ego_state(Source& s) {
  return {s.value(-50, 50), s.value(-50, 50), s.value(-4, 4), s.value(0, 30), s.value(-0.7, 0.7)};
}

void decode(Source& s, Scene& scene, Map& map) {
  scene.time = s.value(0, 100);
  scene.ego = ego_state(s);
  for (int i = s.count(12); i > 0; --i) scene.ego_history.push_back(ego_state(s));
  const int route = s.count(40);
  for (int i = 0; i < route; ++i)
    scene.route.path.push_back({3.0 * i - 10 + s.value(-2, 2), s.value(-3, 3)});
  scene.route.target_speed = s.value(0, 20);
  for (int a = s.count(10); a > 0; --a) {
    AgentTrack t;
    t.id = s.count(15);
    t.type = static_cast<AgentType>(s.count(3));
    t.length = s.value(0.5, 8);
    t.width = s.value(0.5, 3);
    for (int h = s.count(14); h > 0; --h) {
      t.history.push_back({s.value(-60, 60), s.value(-20, 20), s.value(-4, 4), s.value(0, 20)});
    }
    scene.agents.push_back(std::move(t));
  }
  for (int l = s.count(4); l > 0; --l) {
    Lane lane;
    lane.id = s.count(7);
    lane.type = static_cast<LaneType>(s.count(4));  // 4 is not a lane type
    lane.width = s.value(2, 5);
    const double y = s.value(-10, 10);
    for (int i = s.count(30); i > 0; --i)
      lane.centerline.push_back({5.0 * i - 60 + s.value(-1, 1), y + s.value(-1, 1)});
    for (int k = s.count(2); k > 0; --k) lane.successors.push_back(s.count(7));
    map.lanes.push_back(std::move(lane));
  }
  scene.map = s.count(7) == 0 ? nullptr : &map;
}

bool finite(const EgoState& e) {
  return std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.heading) &&
         std::isfinite(e.speed) && std::isfinite(e.steering);
}

void check(const Plan& p) {
  if (p.controls.size() != 10 || p.trajectory.size() != 11) __builtin_trap();
  for (const auto& u : p.controls) {
    if (!std::isfinite(u.accel) || !std::isfinite(u.steering_rate)) __builtin_trap();
  }
  for (const auto& e : p.trajectory) {
    if (!finite(e)) __builtin_trap();
  }
  const bool error = !p.status.is_ok() && p.status.code() != StatusCode::kBudgetExceeded;
  if (p.fallback != error) __builtin_trap();
  if (p.status.code() == StatusCode::kInternal) __builtin_trap();  // a bug by definition
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Source s(data, size);
  Planner& p = planner(s.count(3));
  if (s.count(15) == 0) (void)p.reset();
  Scene scene;
  Map map;
  decode(s, scene, map);
  const Plan& plan = p.plan(scene);
  if (std::getenv("AIMPPI_FUZZ_VERBOSE") != nullptr) {  // which paths a corpus reaches
    std::fprintf(stderr, "%s: %s\n", std::string(to_string(p.options().method)).c_str(),
                 std::string(plan.status.message()).c_str());
  }
  check(plan);
  return 0;
}
