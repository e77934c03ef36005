// Options of the planner, one struct per component. Defaults live here and
// only here; bounds and units live in the option table (aimppi/
// option_fields.hpp; `aimppi options` prints it) and nowhere else. Every
// struct has validate(), which names the first violated field and
// constraint. Options are fixed at setup (Planner construction).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "aimppi/dynamics.hpp"
#include "aimppi/status.hpp"
#include "aimppi/time_grid.hpp"

namespace aimppi {

// Sampling and update of the MPPI core.
struct MppiOptions {
  int samples = 1024;                    // M, control sequences per cycle
  int steps = 40;                        // T, horizon steps
  double dt = kPredictorDt;              // s, step length
  double noise_accel_std = 0.5;          // m/s^2, perturbation std of acceleration
  double noise_steering_rate_std = 0.2;  // rad/s, perturbation std of steering rate
  double temperature = 1.0;              // beta in exp(-(S - rho)/beta)
  // When > 0, beta is instead chosen each cycle (bisection on log beta, 24
  // iterations, beta in [temperature * 1e-3, temperature * 1e6]) so that the
  // effective sample size 1/sum(w^2) is about this fraction of M; this keeps
  // the update's selectivity independent of the cost scale. 0 = fixed beta.
  double target_ess_fraction = 0.03;
  bool include_nominal_sample = true;  // sample 0 is the unperturbed warm start
  // When the scene has agents outside the predictor's training ranges
  // (prediction.check_ranges), this fraction of the samples (the last ones)
  // is drawn around a stop - braking at fallback.decel to standstill along
  // the warm start's steering - instead of around the warm start: with the
  // perturbations alone (noise_accel_std) the samples stay near a plan that
  // commits, and a stop is never tried. 0 = never (default: off;
  // it helps where stopping is safe, before a crossing, and harms merges
  // into fast traffic, where slowing down is the myopic choice -
  // docs/evaluation.md, "Beyond the training ranges").
  double ood_stop_fraction = 0.0;
  // When the ego has been (almost) stopped - speed at most recovery_speed -
  // with its heading at least recovery_heading off the path's at its
  // projection for recovery_delay of scene time, this fraction of the
  // samples (the last ones, before the stop samples) is drawn around a
  // path-following plan (pure pursuit, planner/recovery.hpp) instead of
  // around the warm start, until it moves or straightens. Stopped at an
  // angle to the path, the ego is in a local minimum of the tracking cost:
  // every small move forward first takes it away from the path, so
  // perturbations of a warm start at rest never find the way back. The
  // samples' cost (with the risk) still decides; elsewhere the samples are
  // as without it.
  double recovery_fraction = 0.125;
  double recovery_speed = 0.1;     // m/s
  double recovery_heading = 0.35;  // rad
  double recovery_delay = 1.0;     // s
  std::uint64_t seed = 0x5eed;     // Philox key; plans depend on it and on the cycle count
  Status validate() const;
};

// Path-tracking cost (the weights' units: the option table). Stage cost at
// every step k = 1..T:
//   w_lateral d^2 + w_heading (1 - cos(psi - psi_ref)) + w_speed (v - v_ref)^2
//   + w_accel a^2 + w_steering_rate r^2 + w_steering delta^2
//   + w_accel_change (a_k - a_{k-1})^2 + w_steering_rate_change (r_k - r_{k-1})^2
// and at k = T additionally the terminal terms with the w_terminal_* weights.
// d is the distance of the rear axle to the reference path, psi_ref the
// path's heading at the nearest point.
struct CostOptions {
  double w_lateral = 5.0;
  double w_heading = 50.0;
  double w_speed = 1.0;
  double w_accel = 0.05;
  double w_steering_rate = 0.05;
  double w_steering = 0.0;
  double w_accel_change = 0.05;
  double w_steering_rate_change = 0.05;
  double w_terminal_lateral = 10.0;
  double w_terminal_heading = 20.0;
  double w_terminal_speed = 2.0;
  double path_resolution = 1.0;  // m, the route is resampled at this spacing
  Status validate() const;
};

// Execution resources.
struct ExecutionOptions {
  int threads = 0;              // worker threads of the planner's arena; 0 = all cores
  int chunk_samples = 256;      // samples per parallel task (multiple of 16)
  int max_route_points = 4096;  // capacity of the resampled route
  Status validate() const;
};

// What the planner does when it cannot plan.
struct FallbackOptions {
  double decel = 3.0;  // m/s^2, braking of the fallback plan (clamped to max_decel)
  Status validate() const;
};

// How the other agents enter the cost (the paper's method and baselines,
// all on the same backbone; docs/planner.md).
enum class Method : std::uint8_t {
  kTrackingOnly = 0,  // no prediction: path tracking only (agents ignored)
  kOurs,              // per cluster B ego-conditioned rollouts, per-step mixture weights
  kPredictThenPlan,   // baseline 1: B rollouts, the ego sampled by the model, shared by all
  kRecedingHorizon,   // baseline 2: B rollouts conditioned on the warm start only, shared
  kUnimodal,          // baseline 3: per cluster one most-likely rollout per agent
  kPassive,           // baseline 4: per cluster B rollouts, weights frozen at the first step
};

// "tracking", "ours", "b1" (or "predict-then-plan"), "b2" ("receding-horizon"),
// "b3" ("unimodal"), "b4" ("passive").
std::string_view to_string(Method method);
bool parse_method(std::string_view name, Method* out);
// The names in enum order (the one list), and as "tracking, ours, ... or b4".
std::span<const char* const> method_names();
std::string method_list();

// The predictor and the nested sampling.
// Arithmetic of the predictor's dense products (docs/performance.md).
// kBf16 is the default: on a CPU with AVX512_BF16 it makes the cycle about
// 20 % faster, and its effect on the predictor (largest logit change 1.3e-2
// of the row's scale against the PyTorch fixtures; greedy tokens unchanged)
// is far below the sampling noise the planner averages over. Plans are
// bit-identical whatever the thread count either way, but not between a
// CPU with the instructions and one without.
enum class Precision : std::uint8_t {
  kFloat32 = 0,  // float32 throughout
  kBf16,         // bf16 operands, float32 sums, where the CPU has AVX512_BF16
                 // (chosen at setup; float32 without it, no error) (default)
};

struct PredictionOptions {
  std::string model_path;      // safetensors file of the predictor (needed unless kTrackingOnly)
  int clusters = 8;            // C, k-means clusters of the samples, <= mppi.samples
  int rollouts = 16;           // B, predictor rollouts per cluster
  int max_agents = 8;          // nearest agents predicted (besides the ego)
  double agent_radius = 60.0;  // m, agents farther from the ego are ignored
  int max_map_segments = 256;  // nearest map segments given to the predictor
  double map_radius = 80.0;    // m, lanes are segmented within this distance
  int top_k = 8;               // top-K sampling (0 = whole vocabulary)
  double temperature = 1.0;    // sampling temperature
  int kmeans_iterations = 4;   // Lloyd iterations after the seeded k-means++ start
  Precision precision = Precision::kBf16;  // of the predictor's products (see Precision)
  // Compare each scene with the model file's training ranges and flag the
  // predicted agents outside them (Diagnostics::out_of_distribution,
  // AgentIntent::ood; their risk uses risk.ood_sigma_scale). A model file
  // without ranges is not checked (Diagnostics::ranges_checked = false).
  bool check_ranges = true;
  Status validate() const;
};

enum class RiskEstimator : std::uint8_t {
  kAnalytic = 0,  // exact disk probability per mixture component (default)
  kMonteCarlo,    // agent positions drawn from the mixtures (checked alternative)
};

// Collision risk and its cost (paper eqs. 11-13). Both vehicles are unions of
// `circles` circles along their length covering the box.
struct RiskOptions {
  // m, std of every mixture component, at least R / 200,
  // R = ego + agent circle radius (the risk kernel's domain R / sigma <= 200,
  // checked at setup: with the default 3 circles and the shipped model's
  // 4.8 m x 2.0 m agent box, R = 2.56 m, so sigma >= 0.0128 m). Over that
  // domain the collision probability of a pair disk is within 1e-6 of the
  // exact value (kernels/kernels.hpp, RiskGeometry).
  double sigma = 0.6;
  double w_soft = 100.0;   // cost per unit of joint collision probability per step
  double w_hard = 1000.0;  // cost per step whose probability exceeds `threshold`
  double threshold = 0.1;  // delta of the hard penalty
  int circles = 3;         // circles per vehicle
  RiskEstimator estimator = RiskEstimator::kAnalytic;
  int mc_draws = 512;  // Monte Carlo draws per agent and step
  // Analytic estimator: the disk probability from a table of the exact
  // integral built at setup (512 entries per sigma, linear interpolation,
  // error < 3e-7) instead of the 20-node quadrature per component; the
  // risk stage's cost drops by about an order of magnitude.
  bool tabulated = true;
  // The mixture components of an agent flagged outside the training ranges
  // (prediction.check_ranges) get std sigma * ood_sigma_scale: the predictor
  // is not trusted there, so its rollouts are widened - conservative for
  // the rollouts that pass near the ego, which then cost more.
  // sigma * ood_sigma_scale must also be within the bound of sigma itself
  // (the kernel's domain R / sigma <= 200 only gets easier). 1 = no widening.
  double ood_sigma_scale = 3.0;
  // A flagged agent is also scored on its constant-velocity path (it keeps
  // its speed and heading: neither yields nor brakes), as one more
  // independent collision term beside its widened mixture: outside the
  // training ranges the rollouts' means are not trusted either (agents
  // faster than the data's are predicted to yield as slower ones did).
  // Default on.
  bool ood_worst_case = true;
  Status validate() const;
};

// A soft deadline for one cycle (docs/planner.md, "Time budget"): when the
// prediction stage would not finish within it, fewer clusters are predicted
// (at least one) and the plan is flagged as degraded.
struct BudgetOptions {
  double cycle_ms = 0.0;  // ms; 0 = no budget
  Status validate() const;
};

struct PlannerOptions {
  VehicleParams vehicle;
  MppiOptions mppi;
  CostOptions cost;
  ExecutionOptions execution;
  FallbackOptions fallback;
  Method method = Method::kTrackingOnly;
  PredictionOptions prediction;
  RiskOptions risk;
  BudgetOptions budget;
  Status validate() const;
};

}  // namespace aimppi
