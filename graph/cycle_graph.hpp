// The oneTBB flow graph of one planning cycle, built once at setup:
//
//   start --+--> chunk 0 --+
//           +--> chunk 1 --+--> finish
//           +--> ...     --+
//
// `start` is a broadcast of continue messages; each chunk node runs
// MppiCore::run_chunk on its own sample range; `finish` (a continue_node that
// fires once every chunk has reported) runs MppiCore::finalize. The graph
// lives in a task_arena owned by the planner with the configured number of
// threads, so the planner never touches process-wide TBB settings.
#pragma once

#include <tbb/flow_graph.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <memory>
#include <vector>

#include "aimppi/plan.hpp"
#include "planner/mppi_core.hpp"

namespace aimppi::detail {

class CycleGraph {
 public:
  // threads: arena concurrency (>= 1). The core must outlive the graph.
  CycleGraph(MppiCore& core, int threads);
  ~CycleGraph();
  CycleGraph(const CycleGraph&) = delete;
  CycleGraph& operator=(const CycleGraph&) = delete;

  // Runs the chunks and the finish stage into `plan`; returns when done.
  void run(Plan& plan);

 private:
  using Clock = std::chrono::steady_clock;
  using Node = tbb::flow::continue_node<tbb::flow::continue_msg>;

  MppiCore& core_;
  tbb::task_arena arena_;
  std::unique_ptr<tbb::flow::graph> graph_;
  std::unique_ptr<tbb::flow::broadcast_node<tbb::flow::continue_msg>> start_;
  std::vector<std::unique_ptr<Node>> chunks_;
  std::unique_ptr<Node> finish_;
  Plan* plan_ = nullptr;
  Clock::time_point started_, chunks_done_;
};

}  // namespace aimppi::detail
