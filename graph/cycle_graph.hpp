// The oneTBB flow graph of one planning cycle, built once at setup. It holds
// the two stages of a cycle side by side - the MPPI core (planner/
// mppi_core.hpp: samples, rollouts, tracking cost, update) and, for the
// interaction-aware methods, the interaction stage (planner/interaction.hpp:
// encoding, clustering, prediction, risk, diagnostics) - and is the one place
// where they are wired: the core's samples go to the interaction stage, the
// interaction stage's risk row (one cost per sample, owned here) goes back
// to the core's update.
//
// Path tracking only:
//
//   start --> chunk 0..N-1 --> finish
//
// Interaction-aware methods (streaming per cluster: the risk of one cluster
// runs while the predictor still rolls out another):
//
//   start --> chunk 0..N-1 --> cluster --> predict g --> risk u --> finish
//        \--> encode -------/             (g = 0..G-1)  (u = 0..U-1)
//
// `start` broadcasts a continue message; continue_nodes fire once all their
// predecessors have reported. chunk c runs MppiCore::run_chunk(c); encode
// runs the predictor's shared pass (map keys/values, history), which needs
// no samples, beside the chunks; cluster runs k-means and the ego's forced
// tokens, choosing how many clusters to predict within the time budget; predict g runs the
// predictor for cluster g; risk u scores the samples of unit u against the rollouts of its cluster
// (with one shared group, every unit follows predict 0); finish runs MppiCore::finalize. The graph
// lives in a task_arena owned by the planner with the configured number of threads, so the planner
// never changes process-wide TBB settings.
#pragma once

#include <tbb/flow_graph.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <vector>

#include "aimppi/options.hpp"
#include "aimppi/plan.hpp"
#include "kernels/aligned.hpp"
#include "planner/interaction.hpp"
#include "planner/mppi_core.hpp"

namespace aimppi::detail {

class CycleGraph {
 public:
  // threads: arena concurrency (>= 1). interaction: set up, or null (path
  // tracking). Both stages must outlive the graph.
  CycleGraph(MppiCore& core, InteractionStage* interaction, const PlannerOptions& options,
             int threads);
  ~CycleGraph();
  CycleGraph(const CycleGraph&) = delete;
  CycleGraph& operator=(const CycleGraph&) = delete;

  // The serial start of a cycle: the core's prepare(), then the interaction
  // stage's in the core's frame, then - with agents outside the training
  // ranges - the core's stop samples. Not ok: the scene cannot be planned.
  Status prepare(const Scene& scene);
  // Runs the cycle into `plan` (after prepare()); `started` is when the
  // cycle began (for the budget). Returns the status of the interaction
  // stages (ok for tracking).
  Status run(Plan& plan, std::chrono::steady_clock::time_point started);

 private:
  using Clock = std::chrono::steady_clock;
  using Node = tbb::flow::continue_node<tbb::flow::continue_msg>;

  // Earliest start and latest end of concurrently running nodes of a stage,
  // and the sum of their durations.
  struct Span {
    std::atomic<std::int64_t> first{0}, last{0}, busy{0};
    void reset();
    void record(Clock::time_point a, Clock::time_point b);
    double ms() const;
    double busy_ms() const;
  };

  void on_cluster();
  int affordable_clusters() const;

  MppiCore& core_;
  InteractionStage* interaction_;
  AlignedVector<float> risk_cost_;  // the risk cost of each sample (interaction-aware methods)
  PlannerOptions options_;
  int threads_;
  tbb::task_arena arena_;
  std::unique_ptr<tbb::flow::graph> graph_;
  std::unique_ptr<tbb::flow::broadcast_node<tbb::flow::continue_msg>> start_;
  std::vector<std::unique_ptr<Node>> chunks_, predict_, risk_;
  std::unique_ptr<Node> encode_, cluster_, finish_;

  std::vector<char> tokens_;  // ThreadSanitizer happens-before tokens, one per node
  Plan* plan_ = nullptr;
  Clock::time_point started_, chunks_done_, cluster_done_, finish_start_;
  Status status_;
  bool degraded_ = false;
  Span chunk_span_, encode_span_, predict_span_, risk_span_;
  // Per-cluster costs of the previous cycles (ms of one thread), for the budget.
  double predict_per_group_ms_ = 0.0, risk_thread_ms_ = 0.0, update_ms_ = 0.0;
};

}  // namespace aimppi::detail
