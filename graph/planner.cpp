#include "aimppi/planner.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

#include "engine/model_weights.hpp"
#include "graph/cycle_graph.hpp"
#include "kernels/kernels.hpp"
#include "planner/fallback.hpp"
#include "planner/interaction.hpp"
#include "planner/mppi_core.hpp"

namespace aimppi {

struct Planner::Impl {
  PlannerOptions options;
  PlannerOptions effective;  // what the fallback uses when `options` is invalid
  Status setup_status;
  engine::Model model;
  detail::InteractionStage interaction;
  detail::MppiCore core;
  std::unique_ptr<detail::CycleGraph> graph;
  Plan plan;
  const kernels::KernelTable* kernels = nullptr;

  Status setup(int threads);
};

Status Planner::Impl::setup(int threads) {
  detail::InteractionStage* ia = nullptr;
  if (options.method != Method::kTrackingOnly) {
    if (Status s = engine::Model::load(options.prediction.model_path, &model); !s) return s;
    if (Status s = interaction.setup(options, model, *kernels,
                                     detail::round_up16(options.mppi.samples), threads);
        !s) {
      return s;
    }
    ia = &interaction;
    const int steps = options.mppi.steps;
    plan.diagnostics.intents.assign(options.prediction.max_agents, AgentIntent{});
    plan.diagnostics.collision_profile.assign(steps, 0.0);
    plan.diagnostics.cluster_sizes.assign(options.prediction.clusters, 0);
  }
  core.setup(options, *kernels, ia);
  graph = std::make_unique<detail::CycleGraph>(core, options, threads);
  return Status::ok();
}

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
  int threads = options.execution.threads;
  if (threads <= 0) threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  m.setup_status = m.setup(threads);
  if (!m.setup_status) m.graph.reset();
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
  m.plan.diagnostics.intent_count = 0;
  m.plan.degraded = false;
  if (!m.setup_status) {
    detail::make_fallback_plan(m.effective.vehicle, m.effective.fallback, m.effective.mppi.dt,
                               scene.ego, m.setup_status, m.plan);
    return m.plan;
  }
  Status s = m.core.prepare(scene);
  times.prepare_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (s) s = m.graph->run(m.plan, t0);
  if (!s) {
    detail::make_fallback_plan(m.options.vehicle, m.options.fallback, m.options.mppi.dt, scene.ego,
                               s, m.plan);
  }
  times.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return m.plan;
}

}  // namespace aimppi
