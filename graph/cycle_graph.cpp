#include "graph/cycle_graph.hpp"

namespace aimppi::detail {

namespace {
double ms_between(std::chrono::steady_clock::time_point a,
                  std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
}  // namespace

CycleGraph::CycleGraph(MppiCore& core, int threads) : core_(core), arena_(threads) {
  // The graph attaches to the arena it is constructed in.
  arena_.execute([&] {
    graph_ = std::make_unique<tbb::flow::graph>();
    start_ = std::make_unique<tbb::flow::broadcast_node<tbb::flow::continue_msg>>(*graph_);
    finish_ = std::make_unique<Node>(*graph_, [this](const tbb::flow::continue_msg&) {
      chunks_done_ = Clock::now();
      core_.finalize(*plan_);
    });
    for (int c = 0; c < core_.chunk_count(); ++c) {
      chunks_.push_back(std::make_unique<Node>(
          *graph_, [this, c](const tbb::flow::continue_msg&) { core_.run_chunk(c); }));
      tbb::flow::make_edge(*start_, *chunks_.back());
      tbb::flow::make_edge(*chunks_.back(), *finish_);
    }
  });
}

CycleGraph::~CycleGraph() {
  arena_.execute([&] {
    graph_->wait_for_all();
    finish_.reset();
    chunks_.clear();
    start_.reset();
    graph_.reset();
  });
}

void CycleGraph::run(Plan& plan) {
  plan_ = &plan;
  started_ = Clock::now();
  arena_.execute([&] {
    start_->try_put(tbb::flow::continue_msg());
    graph_->wait_for_all();
  });
  const auto done = Clock::now();
  plan.diagnostics.times.rollout_ms = ms_between(started_, chunks_done_);
  plan.diagnostics.times.update_ms = ms_between(chunks_done_, done);
}

}  // namespace aimppi::detail
