#include "engine/sampler.hpp"

#include <Random123/philox.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>
#include <vector>

#include "engine/dense.hpp"
#include "engine/happens_before.hpp"
#include "engine/predictor.hpp"

namespace aimppi::engine {
namespace {

constexpr std::uint32_t kStream = 0x656e6731u;  // "eng1"
constexpr int kMaxWorkers = 64;

float philox_uniform(std::uint64_t seed, std::uint32_t cycle, std::uint32_t rollout,
                     std::uint32_t agent, std::uint32_t step) {
  using Philox = r123::Philox4x32;
  // The stream tag in the key keeps these draws apart from the MPPI noise,
  // which uses the same seed as its key.
  const Philox::key_type key = {
      {static_cast<std::uint32_t>(seed) ^ kStream, static_cast<std::uint32_t>(seed >> 32)}};
  const Philox::ctr_type ctr = {{rollout, agent, step, cycle}};
  const Philox::ctr_type r = Philox()(ctr, key);
  return static_cast<float>(r[0] >> 8) * (1.0f / 16777216.0f);
}

bool finite_pose(const Pose& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.heading);
}

}  // namespace

Status SamplerOptions::validate() const {
  auto range = [](const char* name, long v, long lo, long hi) {
    if (v < lo || v > hi) {
      return Status::format(StatusCode::kInvalidOption, "sampler.%s = %ld: must be in [%ld, %ld]",
                            name, v, lo, hi);
    }
    return Status::ok();
  };
  if (Status s = range("groups", groups, 1, 1 << 16); !s) return s;
  if (Status s = range("rollouts", rollouts, 1, 1 << 16); !s) return s;
  if (Status s = range("max_agents", max_agents, 1, 4096); !s) return s;
  if (Status s = range("max_map_segments", max_map_segments, 0, 1 << 20); !s) return s;
  if (Status s = range("history_steps", history_steps, 1, 1024); !s) return s;
  if (Status s = range("future_steps", future_steps, 1, 1024); !s) return s;
  if (Status s = range("top_k", top_k, 0, 1 << 16); !s) return s;
  if (Status s = range("workers", workers, 1, kMaxWorkers); !s) return s;
  if (!(temperature > 0.0f) || !std::isfinite(temperature)) {
    return Status::format(StatusCode::kInvalidOption,
                          "sampler.temperature = %g: must be finite and > 0",
                          static_cast<double>(temperature));
  }
  if (static_cast<long>(rollouts) * max_agents > (1L << 22)) {
    return Status(StatusCode::kInvalidOption,
                  "sampler.rollouts * sampler.max_agents: more than 2^22 rows per group");
  }
  return Status::ok();
}

struct Sampler::Impl {
  const Model* model = nullptr;
  SamplerOptions o;
  Status setup;
  Predictor predictor;
  MapCache map;
  Workspace history;               // the shared pass: one rollout of A rows
  std::vector<Workspace> workers;  // one per concurrently running group
  std::atomic<std::uint64_t> busy{0};

  // Call state set by prepare() (prepare_shared() then prepare_plan()).
  bool prepared = false;
  bool shared_ready = false;  // prepare_shared() succeeded, prepare_plan() may follow
  Pose start;                 // the ego's last history pose (forced mode)
  int agents = 0;
  std::uint64_t seed = 0;
  std::uint32_t cycle = 0;
  const float* uniforms = nullptr;  // caller's override or null
  double shared_flops = 0.0;
  Buffer<double> group_flops;      // [groups]
  Buffer<std::int32_t> forced;     // [groups, K] ego tokens
  Buffer<std::uint8_t> simulated;  // [max_agents]

  // Outputs.
  Buffer<std::int32_t> tokens;
  Buffer<float> log_lik, x, y, heading, logits;
  SamplerOutput out;

  // Per-worker selection buffers (indexed like workers).
  struct Select {
    Buffer<float> uniforms, log_lik, scratch;
    Buffer<std::int32_t> tokens, forced, index;
    Buffer<std::uint8_t> active;
  };
  std::vector<Select> select;

  int acquire() {
    const int nw = static_cast<int>(workers.size());
    for (;;) {
      std::uint64_t m = busy.load(std::memory_order_relaxed);
      for (int i = 0; i < nw; ++i) {
        const std::uint64_t bit = std::uint64_t{1} << i;
        if ((m & bit) == 0 && busy.compare_exchange_weak(m, m | bit, std::memory_order_acquire)) {
          return i;
        }
      }
      std::this_thread::yield();
    }
  }
  void release(int i) { busy.fetch_and(~(std::uint64_t{1} << i), std::memory_order_release); }

  Status run(int g);
  void choose(int g, int s, int rows, const float* logits_rows, int ld, bool shared, Select& sel,
              Workspace& ws);
  void advance(int g, int s, Select& sel, Workspace& ws);
};

Sampler::Sampler(const Model& model, const SamplerOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.model = &model;
  m.o = options;
  m.setup = options.validate();
  if (!m.setup) return;
  m.setup = m.predictor.init(model, options.isa, options.bf16);
  if (!m.setup) return;
  const ModelArch& a = model.arch();
  const SamplerOptions& o = m.o;
  const int rows = o.rollouts * o.max_agents;
  m.map.allocate(a, o.max_map_segments);
  m.history.allocate(a, o.max_agents, o.max_map_segments);
  m.workers.resize(o.workers);
  m.select.resize(o.workers);
  const int top = o.top_k > 0 && o.top_k < a.vocab ? o.top_k : 0;
  for (int i = 0; i < o.workers; ++i) {
    m.workers[i].allocate(a, rows, o.max_map_segments);
    Impl::Select& s = m.select[i];
    s.uniforms.assign(rows, 0.0f);
    s.log_lik.assign(rows, 0.0f);
    s.tokens.assign(rows, 0);
    s.forced.assign(rows, -1);
    s.active.assign(rows, 0);
    s.scratch.assign(select_scratch_floats(a.vocab, top), 0.0f);
    s.index.assign(select_scratch_ints(top), 0);
  }
  m.group_flops.assign(o.groups, 0.0);
  m.forced.assign(static_cast<std::size_t>(o.groups) * o.future_steps, 0);
  m.simulated.assign(o.max_agents, 0);
  const std::size_t tok =
      static_cast<std::size_t>(o.groups) * o.max_agents * o.future_steps * o.rollouts;
  m.tokens.assign(tok, -1);
  m.log_lik.assign(tok, 0.0f);
  m.x.assign(tok * kStepsPerToken, 0.0f);
  m.y.assign(tok * kStepsPerToken, 0.0f);
  m.heading.assign(tok * kStepsPerToken, 0.0f);
  if (o.record_logits) m.logits.assign(tok * static_cast<std::size_t>(a.vocab), 0.0f);
}

Sampler::~Sampler() = default;

const Status& Sampler::setup_status() const {
  return impl_->setup;
}
const SamplerOptions& Sampler::options() const {
  return impl_->o;
}
bool Sampler::bf16() const {
  return impl_->setup && impl_->predictor.bf16_kernel() != nullptr;
}

const char* Sampler::isa() const {
  return impl_->setup ? impl_->predictor.kernels().isa : "none";
}
const SamplerOutput& Sampler::output() const {
  return impl_->out;
}

double Sampler::counted_flops() const {
  double f = impl_->shared_flops;
  for (double g : impl_->group_flops) f += g;
  return f;
}

long Sampler::agent_tokens() const {
  const Impl& m = *impl_;
  return static_cast<long>(m.o.groups) * m.o.rollouts * m.agents * m.o.future_steps;
}

Status Sampler::prepare(const SamplerInput& in) {
  if (Status s = prepare_shared(in); !s) return s;
  return prepare_plan(in.ego_plan);
}

Status Sampler::prepare_shared(const SamplerInput& in) {
  Impl& m = *impl_;
  m.prepared = false;
  m.shared_ready = false;
  if (!m.setup) return m.setup;
  const SamplerOptions& o = m.o;
  const ModelArch& a = m.model->arch();
  const int A = in.agents, h = o.history_steps, K = o.future_steps;
  if (A < 1 || A > o.max_agents) {
    return Status::format(StatusCode::kOversizedInput,
                          "sampler input agents = %d: must be in [1, %d]", A, o.max_agents);
  }
  const std::size_t hist = static_cast<std::size_t>(h) * A;
  if (in.history_tokens.size() != hist || in.history_poses.size() != hist ||
      in.history_valid.size() != hist) {
    return Status::format(StatusCode::kInvalidInput,
                          "sampler input history: tokens, poses and valid need %zu entries "
                          "(history_steps x agents)",
                          hist);
  }
  if (static_cast<int>(in.map.size()) > o.max_map_segments) {
    return Status::format(StatusCode::kOversizedInput,
                          "sampler input map: %zu segments, capacity %d", in.map.size(),
                          o.max_map_segments);
  }
  for (std::size_t i = 0; i < hist; ++i) {
    if (!in.history_valid[i]) continue;
    if (in.history_tokens[i] < 0 || in.history_tokens[i] >= a.vocab) {
      return Status::format(StatusCode::kInvalidInput,
                            "sampler input history_tokens[%zu] = %d: outside [0, %d)", i,
                            in.history_tokens[i], a.vocab);
    }
    if (!finite_pose(in.history_poses[i])) {
      return Status::format(StatusCode::kInvalidInput,
                            "sampler input history_poses[%zu] is not finite", i);
    }
  }
  for (std::size_t j = 0; j < in.map.size(); ++j) {
    const MapSegment& s = in.map[j];
    bool ok = std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.heading) &&
              std::isfinite(s.mid_x) && std::isfinite(s.mid_y) && s.type >= 0 &&
              s.type < kLaneTypes;
    for (float f : s.features) ok = ok && std::isfinite(f);
    if (!ok) {
      return Status::format(StatusCode::kInvalidInput,
                            "sampler input map[%zu]: non-finite value or type outside [0, 4)", j);
    }
  }
  const std::size_t last = static_cast<std::size_t>(h - 1) * A;
  if (o.ego == EgoMode::kForced && !in.history_valid[last]) {
    return Status(StatusCode::kInvalidInput,
                  "sampler input: the ego (agent 0) must be valid at the last history step "
                  "to be teacher-forced");
  }
  if (!in.uniforms.empty()) {
    const std::size_t need = static_cast<std::size_t>(o.groups) * o.rollouts * A * K;
    if (in.uniforms.size() != need) {
      return Status::format(StatusCode::kInvalidInput,
                            "sampler input uniforms: %zu values, need groups x rollouts x agents "
                            "x future_steps = %zu",
                            in.uniforms.size(), need);
    }
  }

  m.agents = A;
  m.seed = in.seed;
  m.cycle = in.cycle;
  m.uniforms = in.uniforms.empty() ? nullptr : in.uniforms.data();
  for (double& g : m.group_flops) g = 0.0;
  for (int i = 0; i < A; ++i) m.simulated[i] = in.history_valid[last + i];

  // Map keys/values once per call.
  m.shared_flops = m.predictor.encode_map(in.map.data(), static_cast<int>(in.map.size()), &m.map);

  // The history pass: the same for every rollout, so computed once.
  Workspace& ws = m.history;
  ws.n = A;
  ws.agents = A;
  ws.flops = 0.0;
  for (int& s : ws.ring_step) s = -1;
  for (int t = 0; t < h; ++t) {
    const std::size_t row = static_cast<std::size_t>(t) * A;
    for (int i = 0; i < A; ++i) {
      const Pose p = in.history_poses[row + i];
      const bool v = in.history_valid[row + i] != 0;
      const bool prev = v && t > 0 && in.history_valid[row - A + i] != 0;
      ws.valid[i] = v ? 1 : 0;
      ws.ego[i] = i == 0 ? 1 : 0;
      ws.token[i] = v ? in.history_tokens[row + i] : 0;
      ws.px[i] = v ? p.x : 0.0f;
      ws.py[i] = v ? p.y : 0.0f;
      ws.ph[i] = v ? p.heading : 0.0f;
      ws.pc[i] = std::cos(ws.ph[i]);
      ws.ps[i] = std::sin(ws.ph[i]);
      ws.dx[i] = prev ? p.x - in.history_poses[row - A + i].x : 0.0f;
      ws.dy[i] = prev ? p.y - in.history_poses[row - A + i].y : 0.0f;
    }
    m.predictor.forward(t, m.map, &ws);
  }
  m.shared_flops += ws.flops;

  m.start = in.history_poses[last];
  m.shared_ready = true;
  return Status::ok();
}

Status Sampler::prepare_plan(std::span<const Pose> ego_plan) {
  Impl& m = *impl_;
  m.prepared = false;
  if (!m.setup) return m.setup;
  if (!m.shared_ready) {
    return Status(StatusCode::kInvalidInput,
                  "sampler: prepare_plan() needs a successful prepare_shared() first");
  }
  const SamplerOptions& o = m.o;
  const ModelArch& a = m.model->arch();
  const int K = o.future_steps;
  if (o.ego == EgoMode::kForced) {
    if (ego_plan.size() != static_cast<std::size_t>(o.groups) * K) {
      return Status::format(StatusCode::kInvalidInput,
                            "sampler input ego_plan: %zu poses, forced mode needs groups x "
                            "future_steps = %d",
                            ego_plan.size(), o.groups * K);
    }
    for (std::size_t i = 0; i < ego_plan.size(); ++i) {
      if (!finite_pose(ego_plan[i])) {
        return Status::format(StatusCode::kInvalidInput,
                              "sampler input ego_plan[%zu] is not finite", i);
      }
    }
    // The ego's teacher-forced tokens: rolling matching of each group's plan
    // from the ego's reconstructed pose (the same for all rollouts of a group).
    for (int g = 0; g < o.groups; ++g) {
      Pose cur = m.start;
      for (int s = 0; s < K; ++s) {
        const int k = match_token(m.predictor.vocab(), cur, ego_plan[g * K + s]);
        m.forced[g * K + s] = k;
        cur = apply_token(m.predictor.vocab(), cur, k);
      }
    }
  }

  SamplerOutput& out = m.out;
  out.groups = o.groups;
  out.rollouts = o.rollouts;
  out.agents = m.agents;
  out.steps = K;
  out.vocab = a.vocab;
  out.tokens = m.tokens.data();
  out.log_lik = m.log_lik.data();
  out.x = m.x.data();
  out.y = m.y.data();
  out.heading = m.heading.data();
  out.simulated = m.simulated.data();
  out.logits = o.record_logits ? m.logits.data() : nullptr;
  m.prepared = true;
  return Status::ok();
}

// Chooses the tokens of future step s for `rows` rows of ws (logits row i,
// or row i % agents of the shared history logits when `shared`).
void Sampler::Impl::choose(int g, int s, int rows, const float* lg, int ld, bool shared,
                           Select& sel, Workspace& ws) {
  const int A = agents, K = o.future_steps, B = o.rollouts;
  const ModelArch& a = model->arch();
  for (int i = 0; i < rows; ++i) {
    const int b = i / A, ag = i % A;
    sel.active[i] = ws.valid[i];
    sel.forced[i] = (ag == 0 && o.ego == EgoMode::kForced) ? forced[g * K + s] : -1;
    const std::size_t r = static_cast<std::size_t>(g) * B + b;
    sel.uniforms[i] =
        uniforms != nullptr
            ? uniforms[(r * A + ag) * K + s]
            : philox_uniform(seed, cycle, static_cast<std::uint32_t>(r),
                             static_cast<std::uint32_t>(ag), static_cast<std::uint32_t>(s));
  }
  SelectArgs sa;
  sa.vocab = a.vocab;
  sa.top_k = o.top_k;
  sa.inv_temperature = 1.0f / o.temperature;
  sa.greedy = o.greedy;
  sa.ld = ld;
  sa.scratch = sel.scratch.data();
  sa.index_scratch = sel.index.data();
  // Shared logits: one call per rollout over the A history rows.
  const int calls = shared ? rows / A : 1;
  const int per = shared ? A : rows;
  for (int c = 0; c < calls; ++c) {
    sa.n = per;
    sa.logits = lg;
    sa.uniforms = &sel.uniforms[c * per];
    sa.active = &sel.active[c * per];
    sa.forced = &sel.forced[c * per];
    sa.tokens = &sel.tokens[c * per];
    sa.log_lik = &sel.log_lik[c * per];
    predictor.kernels().select(sa);
  }
  if (o.record_logits) {
    float* dst = &logits[(static_cast<std::size_t>(g) * K + s) * B * A * a.vocab];
    for (int i = 0; i < rows; ++i) {
      const float* src = lg + static_cast<std::size_t>(shared ? i % A : i) * ld;
      std::memcpy(dst + static_cast<std::size_t>(i) * a.vocab, src, sizeof(float) * a.vocab);
    }
  }
}

// Applies the chosen tokens: the five 0.1 s poses of each, the outputs, and
// the rows' state for the next step.
void Sampler::Impl::advance(int g, int s, Select& sel, Workspace& ws) {
  const int A = agents, B = o.rollouts;
  const Vocabulary& v = predictor.vocab();
  for (int i = 0; i < ws.n; ++i) {
    const int b = i / A, ag = i % A;
    const std::size_t ti = out.token_index(g, ag, s, b);
    if (!ws.valid[i]) {
      tokens[ti] = -1;
      log_lik[ti] = 0.0f;
      for (int j = 0; j < kStepsPerToken; ++j) {
        const std::size_t pi = out.pose_index(g, ag, kStepsPerToken * s + j, b);
        x[pi] = ws.px[i];
        y[pi] = ws.py[i];
        heading[pi] = ws.ph[i];
      }
      continue;
    }
    const int k = sel.tokens[i];
    tokens[ti] = k;
    log_lik[ti] = sel.log_lik[i];
    const float x0 = ws.px[i], y0 = ws.py[i], h0 = ws.ph[i], c = ws.pc[i], sn = ws.ps[i];
    Pose p{};
    for (int j = 0; j < kStepsPerToken; ++j) {
      const Pose t = v.pose(k, j);
      p = {x0 + c * t.x - sn * t.y, y0 + sn * t.x + c * t.y, wrap_angle(h0 + t.heading)};
      const std::size_t pi = out.pose_index(g, ag, kStepsPerToken * s + j, b);
      x[pi] = p.x;
      y[pi] = p.y;
      heading[pi] = p.heading;
    }
    ws.dx[i] = p.x - x0;
    ws.dy[i] = p.y - y0;
    ws.px[i] = p.x;
    ws.py[i] = p.y;
    ws.ph[i] = p.heading;
    ws.pc[i] = std::cos(p.heading);
    ws.ps[i] = std::sin(p.heading);
    ws.token[i] = k;
  }
  (void)B;
}

Status Sampler::Impl::run(int g) {
  const int slot = acquire();
  Workspace& ws = workers[slot];
  Select& sel = select[slot];
  const ModelArch& a = model->arch();
  const int A = agents, B = o.rollouts, K = o.future_steps, h = o.history_steps;
  const int n = A * B, cap = ws.capacity, hcap = history.capacity, W = a.window, d = a.d;
  ws.n = n;
  ws.agents = A;
  ws.flops = 0.0;
  // Every rollout starts from the shared history: its ring and state.
  for (int w = 0; w < W; ++w) {
    ws.ring_step[w] = history.ring_step[w];
    for (int i = 0; i < n; ++i) {
      const std::size_t dst = static_cast<std::size_t>(w) * cap + i;
      const std::size_t src = static_cast<std::size_t>(w) * hcap + i % A;
      ws.rpx[dst] = history.rpx[src];
      ws.rpy[dst] = history.rpy[src];
      ws.rph[dst] = history.rph[src];
      ws.rpc[dst] = history.rpc[src];
      ws.rps[dst] = history.rps[src];
      ws.rvalid[dst] = history.rvalid[src];
    }
    for (int l = 0; l < a.layers; ++l) {
      const std::size_t lo = static_cast<std::size_t>(l) * W;
      for (int i = 0; i < n; ++i) {
        const std::size_t dst = ((lo + w) * cap + i) * d;
        const std::size_t src = ((lo + w) * hcap + i % A) * d;
        std::memcpy(&ws.ring_k[dst], &history.ring_k[src], sizeof(float) * d);
        std::memcpy(&ws.ring_v[dst], &history.ring_v[src], sizeof(float) * d);
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    const int s = i % A;
    ws.px[i] = history.px[s];
    ws.py[i] = history.py[s];
    ws.ph[i] = history.ph[s];
    ws.pc[i] = history.pc[s];
    ws.ps[i] = history.ps[s];
    ws.valid[i] = simulated[s];
    ws.ego[i] = s == 0 ? 1 : 0;
    ws.token[i] = history.token[s];
  }
  for (int s = 0; s < K; ++s) {
    if (s == 0) {
      choose(g, 0, n, history.logits.data(), a.vocab, /*shared=*/true, sel, ws);
    } else {
      predictor.forward(h - 1 + s, map, &ws);
      choose(g, s, n, ws.logits.data(), a.vocab, /*shared=*/false, sel, ws);
    }
    advance(g, s, sel, ws);
  }
  group_flops[g] = ws.flops;
  release(slot);
  return Status::ok();
}

Status Sampler::run_group(int group) {
  Impl& m = *impl_;
  if (!m.prepared) {
    return m.setup
               ? Status(StatusCode::kInvalidInput, "sampler: run_group before a successful prepare")
               : m.setup;
  }
  if (group < 0 || group >= m.o.groups) {
    return Status::format(StatusCode::kInvalidInput, "sampler: group %d outside [0, %d)", group,
                          m.o.groups);
  }
  return m.run(group);
}

Status Sampler::run_serial() {
  for (int g = 0; g < impl_->o.groups; ++g) {
    if (Status s = run_group(g); !s) return s;
  }
  return Status::ok();
}

Status Sampler::run_parallel() {
  Impl& m = *impl_;
  if (!m.prepared) return run_group(0);  // the same error
  // One task per group; each group's result depends on the group alone.
  std::atomic<bool> failed{false};
  // ThreadSanitizer tokens (happens_before.hpp): the global one orders the
  // bodies' first reads of their closure after this point.
  const char done = 0;
  aimppi::detail::hb_release(&aimppi::detail::g_hb_graph_start);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, m.o.groups, 1),
      [&](const tbb::blocked_range<int>& r) {
        aimppi::detail::hb_acquire(&aimppi::detail::g_hb_graph_start);
        aimppi::detail::HbTask task(&done);
        for (int g = r.begin(); g != r.end(); ++g) {
          if (!run_group(g)) failed = true;
        }
      },
      tbb::simple_partitioner());
  aimppi::detail::hb_acquire(&done);
  return failed ? Status(StatusCode::kInternal, "sampler: a group failed") : Status::ok();
}

}  // namespace aimppi::engine
