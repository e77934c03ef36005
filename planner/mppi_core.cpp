#include "planner/mppi_core.hpp"

#include <algorithm>
#include <cmath>

#include "aimppi/dynamics.hpp"
#include "planner/recovery.hpp"
#include "planner/scene_checks.hpp"

namespace aimppi::detail {

void MppiCore::setup(const PlannerOptions& options, const kernels::KernelTable& kernels) {
  opt_ = options;
  kernels_ = &kernels;
  const auto& v = options.vehicle;
  bike_ = kernels::bicycle_params(v, options.mppi.dt);
  samples_ = options.mppi.samples;
  steps_ = options.mppi.steps;
  stride_ = round_up16(samples_);
  chunk_ = std::min(options.execution.chunk_samples, stride_);
  chunks_ = (samples_ + chunk_ - 1) / chunk_;

  nominal_accel_.assign(steps_, 0.0f);
  nominal_steering_rate_.assign(steps_, 0.0f);
  stop_accel_.assign(steps_, 0.0f);
  stop_first_ = samples_;
  recovery_accel_.assign(steps_, 0.0f);
  recovery_steering_rate_.assign(steps_, 0.0f);
  recovery_first_ = recovery_end_ = samples_;
  const std::size_t ctrl = static_cast<std::size_t>(steps_) * stride_;
  const std::size_t state = static_cast<std::size_t>(steps_ + 1) * stride_;
  accel_.assign(ctrl, 0.0f);
  steering_rate_.assign(ctrl, 0.0f);
  for (auto* b : {&x_, &y_, &heading_, &speed_, &steering_}) b->assign(state, 0.0f);
  for (auto* b : {&tracking_, &speed_cost_, &effort_, &terminal_, &total_, &weights_, &scratch_})
    b->assign(stride_, 0.0f);
  best_accel_.assign(steps_, 0.0f);
  best_steering_rate_.assign(steps_, 0.0f);
  for (auto* b : {&bx_, &by_, &bh_, &bv_, &bd_}) b->assign(steps_ + 1, 0.0f);
  path_.setup(options.execution.max_route_points);
  reset();
}

void MppiCore::reset() {
  std::fill(nominal_accel_.begin(), nominal_accel_.end(), 0.0f);
  std::fill(nominal_steering_rate_.begin(), nominal_steering_rate_.end(), 0.0f);
  prev_accel_ = prev_steering_rate_ = 0.0f;
  cycle_ = 0;
  stuck_since_ = kNotStuck;
}

void MppiCore::set_warm_start(const float* accel, const float* steering_rate) {
  std::copy(accel, accel + steps_, nominal_accel_.begin());
  std::copy(steering_rate, steering_rate + steps_, nominal_steering_rate_.begin());
}

Status MppiCore::prepare(const Scene& scene) {
  if (!is_finite(scene.ego)) {
    return Status::format(StatusCode::kInvalidInput,
                          "scene.ego is not finite or has negative speed (x=%g y=%g heading=%g "
                          "speed=%g steering=%g)",
                          scene.ego.x, scene.ego.y, scene.ego.heading, scene.ego.speed,
                          scene.ego.steering);
  }
  if (!std::isfinite(scene.time)) {
    return Status::format(StatusCode::kInvalidInput, "scene.time = %g: must be finite", scene.time);
  }
  if (!std::isfinite(scene.route.target_speed) || scene.route.target_speed < 0.0) {
    return Status::format(StatusCode::kInvalidInput,
                          "scene.route.target_speed = %g: must be finite and >= 0",
                          scene.route.target_speed);
  }
  ego_ = scene.ego;
  // Wrapped in double: a float cast of a large angle would lose its turn.
  ego_.heading = wrap_angle(ego_.heading);
  // The path must cover the farthest the ego can travel within the horizon.
  const double horizon = steps_ * opt_.mppi.dt;
  const double vmax = opt_.vehicle.max_speed;
  const double reach = std::min(
      vmax * horizon, ego_.speed * horizon + 0.5 * opt_.vehicle.max_accel * horizon * horizon);
  const double res = opt_.cost.path_resolution;
  if (Status s = path_.build(scene.route, {ego_.x, ego_.y}, 4.0 * res, reach + 8.0 * res, res);
      !s) {
    return s;
  }
  init_[0] = 0.0f;
  init_[1] = 0.0f;
  init_[2] = static_cast<float>(ego_.heading);
  init_[3] = static_cast<float>(std::min(ego_.speed, opt_.vehicle.max_speed));
  init_[4] = static_cast<float>(
      std::clamp(ego_.steering, -opt_.vehicle.max_steering, opt_.vehicle.max_steering));
  target_speed_ = static_cast<float>(std::min(scene.route.target_speed, opt_.vehicle.max_speed));
  stop_first_ = samples_;
  draw_recovery_samples(scene.time);
  return Status::ok();
}

void MppiCore::draw_recovery_samples(double time) {
  recovery_first_ = recovery_end_ = samples_;
  const auto& m = opt_.mppi;
  const int n = static_cast<int>(m.recovery_fraction * samples_);
  if (n <= 0) return;
  // The measured state in the cycle's frame, as the samples start from it.
  EgoState start;
  start.heading = init_[2];
  start.speed = init_[3];
  start.steering = init_[4];
  const kernels::PathView path = path_.view();
  if (start.speed > m.recovery_speed || heading_error(path, start) < m.recovery_heading) {
    stuck_since_ = kNotStuck;
    return;
  }
  // A scene time before the recorded one is a new episode without reset().
  if (stuck_since_ == kNotStuck || time < stuck_since_) stuck_since_ = time;
  if (time - stuck_since_ < m.recovery_delay) return;
  pursuit_controls(path, opt_.vehicle, m.dt, start, target_speed_, steps_, recovery_accel_.data(),
                   recovery_steering_rate_.data());
  recovery_first_ = samples_ - n;
}

void MppiCore::draw_stop_samples() {
  const int n = static_cast<int>(opt_.mppi.ood_stop_fraction * samples_);
  if (n <= 0) return;
  // Braking at the fallback's deceleration to standstill, then holding.
  const double decel = std::min(opt_.fallback.decel, opt_.vehicle.max_decel);
  const double dt = opt_.mppi.dt;
  double v = init_[3];
  for (int t = 0; t < steps_; ++t) {
    const double a = -std::min(decel, v / dt);
    stop_accel_[t] = static_cast<float>(a);
    v = std::max(0.0, v + a * dt);
  }
  stop_first_ = samples_ - n;
  // The recovery samples, if any, move in front of the stop samples.
  const int recovery = recovery_end_ - recovery_first_;
  recovery_end_ = stop_first_;
  recovery_first_ = std::max(1, stop_first_ - recovery);
}

SampleView MppiCore::view() const {
  return {x_.data(),        y_.data(),     heading_.data(),       speed_.data(),
          steering_.data(), accel_.data(), steering_rate_.data(), samples_,
          steps_,           stride_};
}

kernels::TrackingParams MppiCore::tracking_params() const {
  const auto& c = opt_.cost;
  kernels::TrackingParams p;
  p.w_lateral = static_cast<float>(c.w_lateral);
  p.w_heading = static_cast<float>(c.w_heading);
  p.w_speed = static_cast<float>(c.w_speed);
  p.w_accel = static_cast<float>(c.w_accel);
  p.w_steering_rate = static_cast<float>(c.w_steering_rate);
  p.w_steering = static_cast<float>(c.w_steering);
  p.w_accel_change = static_cast<float>(c.w_accel_change);
  p.w_steering_rate_change = static_cast<float>(c.w_steering_rate_change);
  p.w_terminal_lateral = static_cast<float>(c.w_terminal_lateral);
  p.w_terminal_heading = static_cast<float>(c.w_terminal_heading);
  p.w_terminal_speed = static_cast<float>(c.w_terminal_speed);
  p.target_speed = target_speed_;
  p.prev_accel = prev_accel_;
  p.prev_steering_rate = prev_steering_rate_;
  p.s_init = static_cast<float>(path_.ego_s());
  p.resolution = static_cast<float>(path_.resolution());
  p.window_back = 2;
  p.window_ahead =
      static_cast<int>(std::ceil(opt_.vehicle.max_speed * opt_.mppi.dt / path_.resolution())) + 1;
  return p;
}

void MppiCore::run_chunk(int c) {
  const int first = c * chunk_;
  const int n = std::min(chunk_, samples_ - first);
  if (n <= 0) return;
  const auto& k = *kernels_;
  const float sa = static_cast<float>(opt_.mppi.noise_accel_std);
  const float sr = static_cast<float>(opt_.mppi.noise_steering_rate_std);
  for (int t = 0; t < steps_; ++t) {
    float* a = row(accel_, t) + first;
    float* r = row(steering_rate_, t) + first;
    k.gaussian_noise(opt_.mppi.seed, cycle_, static_cast<std::uint32_t>(t),
                     static_cast<std::uint32_t>(first), n, a, r, nullptr, nullptr);
    const float na = nominal_accel_[t], nr = nominal_steering_rate_[t];
    const int stop_from = std::clamp(stop_first_ - first, 0, n);
    const int recovery_from = std::clamp(recovery_first_ - first, 0, stop_from);
    const int recovery_to = std::clamp(recovery_end_ - first, recovery_from, stop_from);
    for (int i = 0; i < recovery_from; ++i) {
      a[i] = na + sa * a[i];
      r[i] = nr + sr * r[i];
    }
    const float qa = recovery_accel_[t], qr = recovery_steering_rate_[t];
    for (int i = recovery_from; i < recovery_to; ++i) {
      a[i] = qa + sa * a[i];
      r[i] = qr + sr * r[i];
    }
    for (int i = recovery_to; i < stop_from; ++i) {
      a[i] = na + sa * a[i];
      r[i] = nr + sr * r[i];
    }
    const float ba = stop_accel_[t];
    for (int i = stop_from; i < n; ++i) {
      a[i] = ba + sa * a[i];
      r[i] = nr + sr * r[i];
    }
    if (first == 0 && opt_.mppi.include_nominal_sample) {
      a[0] = na;
      r[0] = nr;
    }
  }
  kernels::StateRows st{x_.data() + first, y_.data() + first, heading_.data() + first,
                        speed_.data() + first, steering_.data() + first};
  k.rollout(bike_, init_, accel_.data() + first, steering_rate_.data() + first, st, n, steps_,
            stride_);
  const kernels::ConstStateRows cst{st.x, st.y, st.heading, st.speed, st.steering};
  k.tracking_cost(tracking_params(), path_.view(), cst, accel_.data() + first,
                  steering_rate_.data() + first, n, steps_, stride_, scratch_.data() + first,
                  {tracking_.data() + first, speed_cost_.data() + first, effort_.data() + first,
                   terminal_.data() + first});
  for (int i = first; i < first + n; ++i) {
    total_[i] = tracking_[i] + speed_cost_[i] + effort_[i] + terminal_[i];
  }
}

kernels::WeightsSummary MppiCore::compute_weights() {
  const auto& k = *kernels_;
  const double base = opt_.mppi.temperature;
  const double target = opt_.mppi.target_ess_fraction * samples_;
  if (opt_.mppi.target_ess_fraction <= 0.0 || samples_ < 2) {
    temperature_ = base;
    return k.importance_weights(total_.data(), samples_, static_cast<float>(base), weights_.data());
  }
  // ESS grows monotonically with beta: bisect on log beta. The result is a
  // pure function of the costs, so it is as deterministic as they are.
  double lo = std::log(base * 1e-3), hi = std::log(base * 1e6);
  for (int it = 0; it < 24; ++it) {
    const double mid = 0.5 * (lo + hi);
    const auto ws = k.importance_weights(total_.data(), samples_, static_cast<float>(std::exp(mid)),
                                         weights_.data());
    (ws.ess < target ? lo : hi) = mid;
  }
  temperature_ = std::exp(hi);
  return k.importance_weights(total_.data(), samples_, static_cast<float>(temperature_),
                              weights_.data());
}

void MppiCore::finalize(Plan& plan, const float* risk) {
  const auto& k = *kernels_;
  if (risk != nullptr) {
    for (int i = 0; i < samples_; ++i) total_[i] += risk[i];
  }
  const kernels::WeightsSummary ws = compute_weights();
  k.weighted_sum(weights_.data(), accel_.data(), samples_, steps_, stride_, best_accel_.data());
  k.weighted_sum(weights_.data(), steering_rate_.data(), samples_, steps_, stride_,
                 best_steering_rate_.data());

  // Score the chosen sequence with the same kernels (one-sample block).
  kernels::StateRows bst{bx_.data(), by_.data(), bh_.data(), bv_.data(), bd_.data()};
  k.rollout(bike_, init_, best_accel_.data(), best_steering_rate_.data(), bst, 1, steps_, 1);
  float tr = 0, sp = 0, ef = 0, te = 0;
  k.tracking_cost(tracking_params(), path_.view(),
                  {bx_.data(), by_.data(), bh_.data(), bv_.data(), bd_.data()}, best_accel_.data(),
                  best_steering_rate_.data(), 1, steps_, 1, scratch_.data(), {&tr, &sp, &ef, &te});

  // The plan: the chosen controls applied to the measured state in double.
  plan.trajectory[0] = ego_;
  for (int t = 0; t < steps_; ++t) {
    Control u{best_accel_[t], best_steering_rate_[t]}, eff;
    plan.trajectory[t + 1] = step_bicycle(opt_.vehicle, plan.trajectory[t], u, opt_.mppi.dt, &eff);
    plan.controls[t] = eff;
  }
  double mean = 0.0;
  int finite = 0;
  for (int i = 0; i < samples_; ++i) {
    if (std::isfinite(total_[i])) {
      mean += total_[i];
      ++finite;
    }
  }
  auto& d = plan.diagnostics;
  d.cycle = cycle_;
  d.min_cost = ws.min_cost;
  d.mean_cost = finite > 0 ? mean / finite : 0.0;
  d.effective_sample_size = ws.ess;
  d.temperature = temperature_;
  d.chosen = {tr, sp, ef, te, 0.0};  // the risk: InteractionStage::diagnose()
  d.recovery_samples = recovery_end_ - recovery_first_;
  plan.status = Status::ok();
  plan.fallback = false;
  plan.degraded = false;

  // Warm start: shift by one step, repeat the last control.
  for (int t = 0; t + 1 < steps_; ++t) {
    nominal_accel_[t] = best_accel_[t + 1];
    nominal_steering_rate_[t] = best_steering_rate_[t + 1];
  }
  nominal_accel_[steps_ - 1] = best_accel_[steps_ - 1];
  nominal_steering_rate_[steps_ - 1] = best_steering_rate_[steps_ - 1];
  prev_accel_ = static_cast<float>(plan.controls[0].accel);
  prev_steering_rate_ = static_cast<float>(plan.controls[0].steering_rate);
  ++cycle_;
}

}  // namespace aimppi::detail
