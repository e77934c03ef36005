// The planner: one object per vehicle, set up once, then plan() every cycle.
//
// Setup (the constructor) validates the options and allocates every buffer,
// the worker arena and the flow graph; plan() then allocates nothing. plan()
// never throws, aborts or prints: bad input (non-finite states, an empty or
// oversized route, invalid options) yields a Plan whose status names the
// problem and whose controls brake to a stop within the vehicle's limits
// (fallback = true).
//
// Results are deterministic: the same options, the same sequence of scenes
// and the same seed give bit-identical plans whatever the thread count.
//
// Thread-safety: a Planner belongs to one thread at a time; distinct
// Planners are independent. A call to plan() or reset() that overlaps
// another one on the same planner (from another thread) does not wait and
// does not touch the planner: plan() returns a braking fallback from the
// scene's ego state with status busy (fallback = true; that plan lives in
// the calling thread's storage), reset() returns busy. The guard costs one
// atomic exchange per call. It catches overlapping calls only: a plan
// returned to one thread is overwritten by the next call from any thread,
// so hand a planner between threads with your own synchronisation.
// setup_status(), options() and kernel_isa() may be called from any thread.
#pragma once

#include <memory>

#include "aimppi/options.hpp"
#include "aimppi/plan.hpp"
#include "aimppi/types.hpp"

namespace aimppi {

class Planner {
 public:
  explicit Planner(const PlannerOptions& options = PlannerOptions());
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  // Result of setup: not ok when the options were invalid (every plan() is
  // then a fallback carrying this status).
  const Status& setup_status() const;
  const PlannerOptions& options() const;

  // Runs one planning cycle. The returned reference stays valid until the
  // next call to plan() or reset().
  const Plan& plan(const Scene& scene);

  // Forgets the warm start (the next cycle starts from zero controls).
  // Busy (nothing done) while another thread runs plan() or reset().
  Status reset();

  // Name of the SIMD instruction set the kernels dispatched to, e.g. "avx512"
  // (kernels/cpu_features.hpp).
  const char* kernel_isa() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aimppi
