// Google Benchmark of every kernel, each usable variant side by side:
// names are "<kernel>/<isa>/<samples>", registered at run time from
// usable_kernels(). items_per_second counts
//   noise: normal pairs; rollout, tracking, rollout+tracking: rollout-steps
//   (one sample advanced one step, with its cost for the last two);
//   polyline: point-segment tests; weights: samples; weighted_sum: row
//   elements.
// The workload resembles a planning cycle: 40 steps of 0.1 s, controls
// perturbed with the MppiOptions noise (1.0 m/s^2, 0.3 rad/s) around
// cruising at the target speed on a winding 1 m-resolution route.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "aimppi/time_grid.hpp"
#include "kernels/kernels.hpp"

namespace {

using aimppi::kernels::KernelTable;

constexpr int kSteps = 40;

// 64-byte aligned floats, as the planner allocates them.
class AlignedFloats {
 public:
  explicit AlignedFloats(std::size_t n)
      : data_(static_cast<float*>(std::aligned_alloc(64, (n * sizeof(float) + 63) / 64 * 64))),
        n_(n) {
    for (std::size_t i = 0; i < n; ++i) data_[i] = 0.0f;
  }
  ~AlignedFloats() { std::free(data_); }
  AlignedFloats(const AlignedFloats&) = delete;
  AlignedFloats& operator=(const AlignedFloats&) = delete;
  float* data() { return data_; }
  float& operator[](std::size_t i) { return data_[i]; }
  std::size_t size() const { return n_; }

 private:
  float* data_;
  std::size_t n_;
};

struct Route {
  std::vector<float> px, py, ux, uy, len, s0;
  explicit Route(int segments) {
    double x = 0.0, y = 0.0, s = 0.0;
    for (int j = 0; j < segments; ++j) {
      const double theta = 0.4 * std::sin(j / 15.0) + j / 80.0;
      px.push_back(static_cast<float>(x));
      py.push_back(static_cast<float>(y));
      ux.push_back(static_cast<float>(std::cos(theta)));
      uy.push_back(static_cast<float>(std::sin(theta)));
      len.push_back(1.0f);
      s0.push_back(static_cast<float>(s));
      x += std::cos(theta);
      y += std::sin(theta);
      s += 1.0;
    }
  }
  aimppi::kernels::PathView view() const {
    return {px.data(),
            py.data(),
            ux.data(),
            uy.data(),
            len.data(),
            s0.data(),
            static_cast<int>(px.size())};
  }
};

// The inputs of one mixture_risk call (see the "risk_" benchmarks).
struct RiskCase {
  static constexpr int kPoses = 128, kHyps = 16;
  aimppi::kernels::RiskGeometry g;
  std::vector<float> table, ex, ey, ec, es, ax, ay, ac, as, w, p, survival;
  explicit RiskCase(int place) {
    g.ego_circles = g.agent_circles = 3;
    const float ego[3] = {0.2f, 1.4f, 2.6f}, agent[3] = {-1.6f, 0.0f, 1.6f};
    for (int c = 0; c < 3; ++c) {
      g.ego_offsets[c] = ego[c];
      g.agent_offsets[c] = agent[c];
    }
    g.ego_radius = g.agent_radius = 1.25f;
    g.sigma = 0.6;
    aimppi::kernels::tabulate_disk(g, 512, table);
    for (int i = 0; i < kPoses; ++i) {
      const float u = static_cast<float>((i * 7919) % kPoses) / kPoses;
      const float h = 0.05f * std::sin(7.0f * u);
      ex.push_back(40.0f * u);
      ey.push_back(std::sin(13.0f * u));
      ec.push_back(std::cos(h));
      es.push_back(std::sin(h));
      p.push_back(0.0f);
      survival.push_back(1.0f);
    }
    const float side = place == 0 ? 0.0f : (place == 1 ? 6.0f : 40.0f);
    for (int h = 0; h < kHyps; ++h) {
      const float th = 0.1f * std::sin(static_cast<float>(h));
      ax.push_back(12.0f + 1.5f * h);
      ay.push_back(side + 0.3f * std::cos(static_cast<float>(h)));
      ac.push_back(std::cos(th));
      as.push_back(std::sin(th));
      w.push_back(1.0f / kHyps);
    }
  }
};

// One block of n samples over kSteps steps, rows layout with stride n.
struct Workload {
  explicit Workload(int samples)
      : n(samples),
        route(600),
        noise_a(static_cast<std::size_t>(n) * kSteps),
        noise_r(static_cast<std::size_t>(n) * kSteps),
        accel(static_cast<std::size_t>(n) * kSteps),
        rate(static_cast<std::size_t>(n) * kSteps),
        x(static_cast<std::size_t>(n) * (kSteps + 1)),
        y(x.size()),
        heading(x.size()),
        speed(x.size()),
        steering(x.size()),
        tracking(n),
        speed_cost(n),
        effort(n),
        terminal(n),
        scratch(n),
        weights(n) {
    const KernelTable& scalar = aimppi::kernels::scalar_kernels();
    for (int k = 0; k < kSteps; ++k) {
      scalar.gaussian_noise(0x5eed, 1, static_cast<std::uint32_t>(k), 0, n, noise_a.data() + k * n,
                            noise_r.data() + k * n, nullptr, nullptr);
    }
    for (std::size_t i = 0; i < noise_r.size(); ++i) noise_r[i] *= 0.3f;
    reset_controls();
    scalar.rollout(bicycle, init, accel.data(), rate.data(), states(), n, kSteps, n);
    scalar.tracking_cost(tracking_params(), route.view(), const_states(), accel.data(), rate.data(),
                         n, kSteps, n, scratch.data(), costs());
    for (int i = 0; i < n; ++i) {
      weights[i] = tracking[i] + speed_cost[i] + effort[i] + terminal[i];
    }
  }
  void reset_controls() {
    for (std::size_t i = 0; i < accel.size(); ++i) {
      accel[i] = noise_a[i];
      rate[i] = noise_r[i];
    }
  }
  aimppi::kernels::StateRows states() {
    return {x.data(), y.data(), heading.data(), speed.data(), steering.data()};
  }
  aimppi::kernels::ConstStateRows const_states() {
    return {x.data(), y.data(), heading.data(), speed.data(), steering.data()};
  }
  aimppi::kernels::CostRows costs() {
    return {tracking.data(), speed_cost.data(), effort.data(), terminal.data()};
  }
  static aimppi::kernels::TrackingParams tracking_params() {
    aimppi::kernels::TrackingParams p{};
    p.w_lateral = 2.0f, p.w_heading = 4.0f, p.w_speed = 0.5f;
    p.w_accel = 0.05f, p.w_steering_rate = 0.5f, p.w_steering = 0.5f;
    p.w_accel_change = 0.5f, p.w_steering_rate_change = 2.0f;
    p.w_terminal_lateral = 10.0f, p.w_terminal_heading = 20.0f, p.w_terminal_speed = 2.0f;
    p.target_speed = 10.0f;
    p.s_init = 0.0f;
    p.resolution = 1.0f;
    p.window_back = 2;
    p.window_ahead = 6;
    return p;
  }

  int n;
  aimppi::kernels::BicycleParams bicycle =
      aimppi::kernels::bicycle_params(aimppi::VehicleParams(), aimppi::kPredictorDt);
  float init[5] = {0.0f, 0.0f, 0.0f, 10.0f, 0.0f};
  Route route;
  AlignedFloats noise_a, noise_r, accel, rate;
  AlignedFloats x, y, heading, speed, steering;
  AlignedFloats tracking, speed_cost, effort, terminal, scratch, weights;
};

void register_variant(const KernelTable* t, const std::shared_ptr<Workload>& w) {
  const std::string suffix = std::string("/") + t->isa + "/" + std::to_string(w->n);
  const std::int64_t rollout_steps = static_cast<std::int64_t>(w->n) * kSteps;

  benchmark::RegisterBenchmark(("noise" + suffix).c_str(), [t, w, rollout_steps](
                                                               benchmark::State& state) {
    for (auto _ : state) {
      for (int k = 0; k < kSteps; ++k) {
        t->gaussian_noise(0x5eed, 2, static_cast<std::uint32_t>(k), 0, w->n,
                          w->accel.data() + k * w->n, w->rate.data() + k * w->n, nullptr, nullptr);
      }
      benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(state.iterations() * rollout_steps);
  });

  benchmark::RegisterBenchmark(("rollout" + suffix).c_str(),
                               [t, w, rollout_steps](benchmark::State& state) {
                                 w->reset_controls();
                                 for (auto _ : state) {
                                   t->rollout(w->bicycle, w->init, w->accel.data(), w->rate.data(),
                                              w->states(), w->n, kSteps, w->n);
                                   benchmark::ClobberMemory();
                                 }
                                 state.SetItemsProcessed(state.iterations() * rollout_steps);
                               });

  benchmark::RegisterBenchmark(
      ("tracking" + suffix).c_str(), [t, w, rollout_steps](benchmark::State& state) {
        w->reset_controls();
        aimppi::kernels::scalar_kernels().rollout(w->bicycle, w->init, w->accel.data(),
                                                  w->rate.data(), w->states(), w->n, kSteps, w->n);
        const auto params = Workload::tracking_params();
        for (auto _ : state) {
          t->tracking_cost(params, w->route.view(), w->const_states(), w->accel.data(),
                           w->rate.data(), w->n, kSteps, w->n, w->scratch.data(), w->costs());
          benchmark::ClobberMemory();
        }
        state.SetItemsProcessed(state.iterations() * rollout_steps);
      });

  benchmark::RegisterBenchmark(
      ("rollout+tracking" + suffix).c_str(), [t, w, rollout_steps](benchmark::State& state) {
        w->reset_controls();
        const auto params = Workload::tracking_params();
        for (auto _ : state) {
          t->rollout(w->bicycle, w->init, w->accel.data(), w->rate.data(), w->states(), w->n,
                     kSteps, w->n);
          t->tracking_cost(params, w->route.view(), w->const_states(), w->accel.data(),
                           w->rate.data(), w->n, kSteps, w->n, w->scratch.data(), w->costs());
          benchmark::ClobberMemory();
        }
        state.SetItemsProcessed(state.iterations() * rollout_steps);
      });

  constexpr int kWindow = 16;  // segments searched per point
  benchmark::RegisterBenchmark(("polyline" + suffix).c_str(), [t, w](benchmark::State& state) {
    const float* x = w->x.data() + static_cast<std::size_t>(w->n) * 20;  // states at step 20
    const float* y = w->y.data() + static_cast<std::size_t>(w->n) * 20;
    for (auto _ : state) {
      t->polyline_distance(w->route.view(), 8, 8 + kWindow, x, y, w->n, w->tracking.data(),
                           w->speed_cost.data(), w->effort.data(), w->scratch.data());
      benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(state.iterations() * w->n * kWindow);
  });

  benchmark::RegisterBenchmark(("weights" + suffix).c_str(), [t, w](benchmark::State& state) {
    // Costs from the workload's rollout; weights written to a separate row.
    for (auto _ : state) {
      benchmark::DoNotOptimize(
          t->importance_weights(w->weights.data(), w->n, 1.0f, w->terminal.data()));
      benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(state.iterations() * w->n);
  });

  benchmark::RegisterBenchmark(
      ("weighted_sum" + suffix).c_str(), [t, w, rollout_steps](benchmark::State& state) {
        float out[kSteps];
        for (auto _ : state) {
          t->weighted_sum(w->terminal.data(), w->accel.data(), w->n, kSteps, w->n, out);
          benchmark::DoNotOptimize(out);
          benchmark::ClobberMemory();
        }
        state.SetItemsProcessed(state.iterations() * rollout_steps);
      });

  // Disk probabilities: a mixture as the risk stage meets it, a quarter of
  // the pairs inside the integration window (the rest cost a comparison)
  // and, separately, every pair inside it (the worst case).
  for (const bool all_near : {false, true}) {
    auto pairs = std::make_shared<std::vector<float>>(2 * static_cast<std::size_t>(w->n));
    for (int i = 0; i < w->n; ++i) {
      const float u = static_cast<float>((i * 7919) % 1000) / 1000.0f;
      const bool near = all_near || i % 4 == 0;
      (*pairs)[i] = near ? 2.0f + 6.0f * u : 20.0f + 40.0f * u;  // a = d / sigma
      (*pairs)[w->n + i] = 3.0f + 2.0f * u;                      // b = R / sigma
    }
    benchmark::RegisterBenchmark(((all_near ? "disk_near" : "disk_mixed") + suffix).c_str(),
                                 [t, w, pairs](benchmark::State& state) {
                                   for (auto _ : state) {
                                     t->disk_probability(pairs->data(), pairs->data() + w->n, w->n,
                                                         w->scratch.data());
                                     benchmark::ClobberMemory();
                                   }
                                   state.SetItemsProcessed(state.iterations() * w->n);
                                 });
  }

  // Collision risk as the risk stage calls it at W-ref: one cluster's 128
  // ego poses along a lane (x 0-40 m, y within 1 m) against one agent's 16
  // rollouts, the disk table at 512 entries per sigma (sigma 0.6 m, a car's
  // three circles each). "near": the agent's components among the poses
  // (every lane in reach); "mixed": 6 m to the side, a third of the poses
  // in reach (the cull packs them); "far": 40 m away (every lane culled).
  for (const int place : {0, 1, 2}) {
    if (w->n != 1024) break;  // one size: the case is fixed
    auto rc = std::make_shared<RiskCase>(place);
    const char* names[3] = {"risk_near/", "risk_mixed/", "risk_far/"};
    const std::string name = std::string(names[place]) + t->isa;
    benchmark::RegisterBenchmark(name.c_str(), [t, rc](benchmark::State& st) {
      for (auto _ : st) {
        t->mixture_risk(rc->g, rc->ex.data(), rc->ey.data(), rc->ec.data(), rc->es.data(),
                        RiskCase::kPoses, rc->ax.data(), rc->ay.data(), rc->ac.data(),
                        rc->as.data(), rc->w.data(), RiskCase::kHyps, rc->p.data(),
                        rc->survival.data());
        benchmark::ClobberMemory();
      }
      // Lane-component pairs.
      st.SetItemsProcessed(st.iterations() * RiskCase::kPoses * RiskCase::kHyps);
    });
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  for (int n : {1024, 4096}) {
    auto workload = std::make_shared<Workload>(n);
    for (const KernelTable* t : aimppi::kernels::usable_kernels()) register_variant(t, workload);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
