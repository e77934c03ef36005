#include "aimppi/planner.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

#include "graph/cycle_graph.hpp"
#include "kernels/kernels.hpp"
#include "planner/fallback.hpp"
#include "planner/mppi_core.hpp"

namespace aimppi {

struct Planner::Impl {
  PlannerOptions options;
  PlannerOptions effective;  // what the fallback uses when `options` is invalid
  Status setup_status;
  detail::MppiCore core;
  std::unique_ptr<detail::CycleGraph> graph;
  Plan plan;
  const kernels::KernelTable* kernels = nullptr;
};

Planner::Planner(const PlannerOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  m.kernels = &kernels::best_kernels();
  m.setup_status = options.validate();
  if (m.setup_status) {
    m.effective = options;
  } else {
    // Keep the parts of the invalid options that the fallback can still use.
    if (options.vehicle.validate()) m.effective.vehicle = options.vehicle;
    if (options.fallback.validate()) m.effective.fallback = options.fallback;
    if (options.mppi.validate()) m.effective.mppi = options.mppi;
  }
  const int steps = m.effective.mppi.steps;
  m.plan.controls.assign(steps, Control{});
  m.plan.trajectory.assign(steps + 1, EgoState{});
  if (!m.setup_status) return;

  m.core.setup(options, *m.kernels);
  int threads = options.execution.threads;
  if (threads <= 0) threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  m.graph = std::make_unique<detail::CycleGraph>(m.core, threads);
}

Planner::~Planner() = default;

const Status& Planner::setup_status() const {
  return impl_->setup_status;
}
const PlannerOptions& Planner::options() const {
  return impl_->options;
}
const char* Planner::kernel_isa() const {
  return impl_->kernels->isa;
}

void Planner::reset() {
  if (impl_->setup_status) impl_->core.reset();
}

const Plan& Planner::plan(const Scene& scene) {
  using Clock = std::chrono::steady_clock;
  Impl& m = *impl_;
  const auto t0 = Clock::now();
  auto& times = m.plan.diagnostics.times;
  times = {};
  if (!m.setup_status) {
    detail::make_fallback_plan(m.effective.vehicle, m.effective.fallback, m.effective.mppi.dt,
                               scene.ego, m.setup_status, m.plan);
    return m.plan;
  }
  Status s = m.core.prepare(scene);
  const auto t1 = Clock::now();
  times.prepare_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  if (!s) {
    detail::make_fallback_plan(m.options.vehicle, m.options.fallback, m.options.mppi.dt, scene.ego,
                               s, m.plan);
  } else {
    m.graph->run(m.plan);
  }
  times.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return m.plan;
}

}  // namespace aimppi
