#include "aimppi/planner.hpp"

#include <algorithm>
#include <atomic>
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
  // Held by plan() and reset() for their whole run: a second thread that
  // finds it taken gets a busy plan instead of racing on the buffers.
  std::atomic<bool> in_use{false};

  Status setup(int threads);
  const Plan& run_cycle(const Scene& scene);
  const Plan& busy_plan(const Scene& scene) const;
};

namespace {

// Every cycle that ends past its budget says so, degraded or not (the
// budget only lowers the clusters; the fixed stages can still overrun it).
void flag_overrun(const BudgetOptions& budget, Plan& plan) {
  const double total = plan.diagnostics.times.total_ms;
  if (budget.cycle_ms <= 0.0 || total <= budget.cycle_ms) return;
  plan.over_budget = true;
  if (plan.status.is_ok()) {
    plan.status =
        Status::format(StatusCode::kBudgetExceeded, "budget.cycle_ms = %g: the cycle took %.2f ms",
                       budget.cycle_ms, total);
  }
}

// Takes the planner's guard for one call; taken() is false when another
// thread holds it.
class Guard {
 public:
  explicit Guard(std::atomic<bool>& flag)
      : flag_(flag), taken_(!flag.exchange(true, std::memory_order_acquire)) {}
  ~Guard() {
    if (taken_) flag_.store(false, std::memory_order_release);
  }
  Guard(const Guard&) = delete;
  Guard& operator=(const Guard&) = delete;
  bool taken() const { return taken_; }

 private:
  std::atomic<bool>& flag_;
  bool taken_;
};

}  // namespace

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
  core.setup(options, *kernels);
  graph = std::make_unique<detail::CycleGraph>(core, ia, options, threads);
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

Status Planner::reset() {
  Guard guard(impl_->in_use);
  if (!guard.taken()) {
    return Status(StatusCode::kBusy,
                  "planner: reset() while another thread runs plan() or reset()");
  }
  if (impl_->setup_status) impl_->core.reset();
  return Status::ok();
}

const Plan& Planner::plan(const Scene& scene) {
  Guard guard(impl_->in_use);
  return guard.taken() ? impl_->run_cycle(scene) : impl_->busy_plan(scene);
}

// The braking fallback for a call that found the planner in use. It cannot
// touch the planner's own Plan (the other thread is writing it), so it lives
// in the calling thread's storage: sized on a thread's first busy call (the
// only allocation, on a path that is a caller's error), valid until that
// thread's next busy call.
const Plan& Planner::Impl::busy_plan(const Scene& scene) const {
  thread_local Plan busy;
  const auto steps = static_cast<std::size_t>(effective.mppi.steps);
  if (busy.controls.size() != steps) {
    busy.controls.assign(steps, Control{});
    busy.trajectory.assign(steps + 1, EgoState{});
  }
  busy.diagnostics = Diagnostics{};
  detail::make_fallback_plan(effective.vehicle, effective.fallback, effective.mppi.dt, scene.ego,
                             Status(StatusCode::kBusy,
                                    "planner: plan() called while another thread runs plan() or "
                                    "reset() on the same planner; one thread per planner"),
                             busy);
  return busy;
}

const Plan& Planner::Impl::run_cycle(const Scene& scene) {
  using Clock = std::chrono::steady_clock;
  Impl& m = *this;
  const auto t0 = Clock::now();
  auto& times = m.plan.diagnostics.times;
  times = {};
  m.plan.diagnostics.intent_count = 0;
  m.plan.degraded = false;
  m.plan.over_budget = false;
  if (!m.setup_status) {
    detail::make_fallback_plan(m.effective.vehicle, m.effective.fallback, m.effective.mppi.dt,
                               scene.ego, m.setup_status, m.plan);
    return m.plan;
  }
  Status s = m.graph->prepare(scene);
  times.prepare_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (s) s = m.graph->run(m.plan, t0);
  if (!s) {
    detail::make_fallback_plan(m.options.vehicle, m.options.fallback, m.options.mppi.dt, scene.ego,
                               s, m.plan);
  }
  times.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  flag_overrun(m.options.budget, m.plan);
  return m.plan;
}

}  // namespace aimppi
