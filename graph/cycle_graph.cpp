#include "graph/cycle_graph.hpp"

#include <algorithm>
#include <cmath>

#include "engine/happens_before.hpp"

namespace aimppi::detail {

namespace {
double ms_between(std::chrono::steady_clock::time_point a,
                  std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
std::int64_t ticks(std::chrono::steady_clock::time_point t) {
  return t.time_since_epoch().count();
}
}  // namespace

void CycleGraph::Span::reset() {
  first = INT64_MAX;
  last = INT64_MIN;
  busy = 0;
}

void CycleGraph::Span::record(Clock::time_point a, Clock::time_point b) {
  std::int64_t v = first.load();
  while (ticks(a) < v && !first.compare_exchange_weak(v, ticks(a))) {
  }
  v = last.load();
  while (ticks(b) > v && !last.compare_exchange_weak(v, ticks(b))) {
  }
  busy.fetch_add(ticks(b) - ticks(a));
}

double CycleGraph::Span::ms() const {
  if (first.load() == INT64_MAX) return 0.0;
  return std::chrono::duration<double, std::milli>(Clock::duration(last.load() - first.load()))
      .count();
}

double CycleGraph::Span::busy_ms() const {
  return std::chrono::duration<double, std::milli>(Clock::duration(busy.load())).count();
}

CycleGraph::CycleGraph(MppiCore& core, InteractionStage* interaction, const PlannerOptions& options,
                       int threads)
    : core_(core),
      interaction_(interaction),
      options_(options),
      threads_(threads),
      arena_(threads) {
  InteractionStage* ia = interaction_;
  if (ia != nullptr) risk_cost_.assign(static_cast<std::size_t>(core_.stride()), 0.0f);
  // Happens-before tokens, one per node (engine/happens_before.hpp): each
  // body acquires its predecessors' tokens and releases its own.
  const int chunks = core_.chunk_count();
  const int groups = ia != nullptr ? ia->groups() : 0, units = ia != nullptr ? ia->units() : 0;
  tokens_.assign(static_cast<std::size_t>(4 + chunks + groups + units), 0);
  const char* start_token = &tokens_[0];
  const char* encode_token = &tokens_[1];
  const char* cluster_token = &tokens_[2];
  const char* finish_token = &tokens_[3];
  auto chunk_token = [this](int c) { return &tokens_[4 + c]; };
  auto predict_token = [this, chunks](int g) { return &tokens_[4 + chunks + g]; };
  auto risk_token = [this, chunks, groups](int u) { return &tokens_[4 + chunks + groups + u]; };
  auto after_chunks = [this, chunks, chunk_token] {
    for (int c = 0; c < chunks; ++c) hb_acquire(chunk_token(c));
  };
  // The graph attaches to the arena it is constructed in.
  arena_.execute([&] {
    using tbb::flow::continue_msg;
    using tbb::flow::make_edge;
    graph_ = std::make_unique<tbb::flow::graph>();
    start_ = std::make_unique<tbb::flow::broadcast_node<continue_msg>>(*graph_);
    finish_ = std::make_unique<Node>(*graph_, [=, this](const continue_msg&) {
      hb_acquire(&g_hb_graph_start);
      if (ia == nullptr) {
        after_chunks();
      } else {
        for (int u = 0; u < units; ++u) hb_acquire(risk_token(u));
      }
      HbTask task(finish_token);
      finish_start_ = Clock::now();
      if (!status_) return;
      if (ia == nullptr) {
        core_.finalize(*plan_);
      } else {
        core_.finalize(*plan_, risk_cost_.data());
        ia->diagnose(core_.chosen(), core_.weights(), core_.samples(), plan_->diagnostics);
      }
    });
    for (int c = 0; c < chunks; ++c) {
      chunks_.push_back(std::make_unique<Node>(*graph_, [=, this](const continue_msg&) {
        hb_acquire(&g_hb_graph_start);
        hb_acquire(start_token);
        HbTask task(chunk_token(c));
        const auto a = Clock::now();
        core_.run_chunk(c);
        chunk_span_.record(a, Clock::now());
      }));
      make_edge(*start_, *chunks_.back());
    }
    if (ia == nullptr) {
      for (auto& c : chunks_) make_edge(*c, *finish_);
      return;
    }
    // The predictor's shared pass needs no samples: it runs beside the chunks.
    encode_ = std::make_unique<Node>(*graph_, [=, this](const continue_msg&) {
      hb_acquire(&g_hb_graph_start);
      hb_acquire(start_token);
      HbTask task(encode_token);
      const auto a = Clock::now();
      (void)ia->encode();  // its status reaches the cycle through cluster()
      encode_span_.record(a, Clock::now());
    });
    make_edge(*start_, *encode_);
    cluster_ = std::make_unique<Node>(*graph_, [=, this](const continue_msg&) {
      hb_acquire(&g_hb_graph_start);
      after_chunks();
      hb_acquire(encode_token);
      HbTask task(cluster_token);
      on_cluster();
    });
    for (auto& c : chunks_) make_edge(*c, *cluster_);
    make_edge(*encode_, *cluster_);
    for (int g = 0; g < groups; ++g) {
      predict_.push_back(std::make_unique<Node>(*graph_, [=, this](const continue_msg&) {
        hb_acquire(&g_hb_graph_start);
        hb_acquire(cluster_token);
        HbTask task(predict_token(g));
        if (!status_ || g >= ia->active_groups()) return;
        const auto a = Clock::now();
        ia->predict(g);
        predict_span_.record(a, Clock::now());
      }));
      make_edge(*cluster_, *predict_.back());
    }
    const bool shared = groups == 1;
    for (int u = 0; u < units; ++u) {
      risk_.push_back(std::make_unique<Node>(*graph_, [=, this](const continue_msg&) {
        hb_acquire(&g_hb_graph_start);
        hb_acquire(predict_token(shared ? 0 : u));
        HbTask task(risk_token(u));
        if (!status_ || ia->unit_group(u) < 0) return;
        const auto a = Clock::now();
        ia->risk(u, core_.view(), risk_cost_.data());
        risk_span_.record(a, Clock::now());
      }));
      make_edge(*predict_[shared ? 0 : u], *risk_.back());
      make_edge(*risk_.back(), *finish_);
    }
  });
}

CycleGraph::~CycleGraph() {
  arena_.execute([&] {
    graph_->wait_for_all();
    for (const char& t : tokens_) hb_acquire(&t);
    finish_.reset();
    cluster_.reset();
    encode_.reset();
    risk_.clear();
    predict_.clear();
    chunks_.clear();
    start_.reset();
    graph_.reset();
  });
}

// How many clusters fit the remaining budget, from the costs of the
// previous cycles (all of them on the first cycle): each cluster costs one
// group's prediction, while the risk stage scores every sample against its
// own cluster's rollouts whatever the cluster count, so its whole cost is
// taken off the budget first (when even one cluster does not fit, one is
// predicted and the cycle ends flagged over budget).
int CycleGraph::affordable_clusters() const {
  const int configured = interaction_->groups();
  if (options_.budget.cycle_ms <= 0.0 || configured <= 1 || predict_per_group_ms_ <= 0.0) {
    return configured;
  }
  const double remaining =
      options_.budget.cycle_ms - ms_between(started_, Clock::now()) - update_ms_;
  const double fit = std::floor((remaining * threads_ - risk_thread_ms_) / predict_per_group_ms_);
  return static_cast<int>(std::clamp(fit, 1.0, static_cast<double>(configured)));
}

void CycleGraph::on_cluster() {
  chunks_done_ = Clock::now();
  const int configured = interaction_->groups();
  const int active = affordable_clusters();
  degraded_ = active < configured;
  status_ = interaction_->cluster(core_.view(), active);
  cluster_done_ = Clock::now();
}

Status CycleGraph::prepare(const Scene& scene) {
  if (Status s = core_.prepare(scene); !s) return s;
  if (interaction_ == nullptr) return Status::ok();
  std::fill(risk_cost_.begin(), risk_cost_.end(), 0.0f);
  if (Status s = interaction_->prepare(scene, core_.origin()); !s) return s;
  if (interaction_->flagged_agents() > 0) core_.draw_stop_samples();
  return Status::ok();
}

Status CycleGraph::run(Plan& plan, Clock::time_point started) {
  plan_ = &plan;
  started_ = started;
  status_ = Status::ok();
  degraded_ = false;
  chunk_span_.reset();
  encode_span_.reset();
  predict_span_.reset();
  risk_span_.reset();
  const auto t0 = Clock::now();
  chunks_done_ = cluster_done_ = t0;
  arena_.execute([&] {
    hb_release(&g_hb_graph_start);
    hb_release(&tokens_[0]);
    start_->try_put(tbb::flow::continue_msg());
    graph_->wait_for_all();
    for (const char& t : tokens_) hb_acquire(&t);  // every body has ended
  });
  const auto done = Clock::now();
  auto& t = plan.diagnostics.times;
  InteractionStage* ia = interaction_;
  if (ia == nullptr) {
    t.rollout_ms = ms_between(t0, finish_start_);
  } else {
    t.rollout_ms = chunk_span_.ms();
    t.encode_ms = encode_span_.ms();
    t.cluster_ms = ms_between(chunks_done_, cluster_done_);
    t.predict_ms = predict_span_.ms();
    t.risk_ms = risk_span_.ms();
    t.predict_work_ms = predict_span_.busy_ms();
    t.risk_work_ms = risk_span_.busy_ms();
    // Thread-ms per predicted cluster and of the whole risk stage (spans
    // times the threads they could use: a core taken by another process
    // shows as a longer span), smoothed, for the next cycle's budget.
    const int active = std::max(1, ia->active_groups());
    const double par = std::min(threads_, active);
    const double g_ms = t.predict_ms * par / active;
    const double r_ms = t.risk_ms * par;
    predict_per_group_ms_ = predict_per_group_ms_ > 0 ? 0.5 * (predict_per_group_ms_ + g_ms) : g_ms;
    risk_thread_ms_ = risk_thread_ms_ > 0 ? 0.5 * (risk_thread_ms_ + r_ms) : r_ms;
  }
  t.update_ms = ms_between(finish_start_, done);
  update_ms_ = t.update_ms;
  if (status_ && degraded_) {
    plan.degraded = true;
    plan.status = Status::format(StatusCode::kBudgetExceeded,
                                 "budget.cycle_ms = %g: predicted %d of %d clusters",
                                 options_.budget.cycle_ms, ia->active_groups(), ia->groups());
  }
  return status_;
}

}  // namespace aimppi::detail
