// Numerical kernels of the MPPI core: a scalar reference and xsimd variants
// of each, selected at run time through a KernelTable.
//
// Contract shared by every kernel:
//  - no allocation, no threads, no exceptions, no I/O;
//  - pointers need not be aligned (the planner aligns its buffers to 64 bytes,
//    tests also pass misaligned views); sizes may be any n >= 0;
//  - "rows" layout: a block of samples is stored time-major, element
//    [k * stride + i] is sample i at step k; SIMD lanes run over samples i.
//
// Accuracy: the SIMD variants use xsimd's vectorised exp/log/sin/cos/tan;
// tests/kernels compare them with the scalar reference (tolerances there).
// Integer outputs (Philox) are bit-identical across variants.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "aimppi/dynamics.hpp"

namespace aimppi::kernels {

// Limits of the kinematic bicycle, float copies of aimppi::VehicleParams
// made by bicycle_params() (the defaults live there, not here).
struct BicycleParams {
  float dt = 0.0f;  // s
  float wheelbase = 0.0f;
  float max_steering = 0.0f;
  float max_steering_rate = 0.0f;
  float max_accel = 0.0f;
  float max_decel = 0.0f;  // magnitude
  float max_speed = 0.0f;
};

inline BicycleParams bicycle_params(const VehicleParams& v, double dt) {
  return {static_cast<float>(dt),
          static_cast<float>(v.wheelbase),
          static_cast<float>(v.max_steering),
          static_cast<float>(v.max_steering_rate),
          static_cast<float>(v.max_accel),
          static_cast<float>(v.max_decel),
          static_cast<float>(v.max_speed)};
}

// State rows of a block: each array holds (steps + 1) rows of `stride` floats.
struct StateRows {
  float* x;
  float* y;
  float* heading;
  float* speed;
  float* steering;
};
struct ConstStateRows {
  const float* x;
  const float* y;
  const float* heading;
  const float* speed;
  const float* steering;
};

// A polyline resampled into segments, structure of arrays. Segment j starts
// at (px[j], py[j]), has unit direction (ux[j], uy[j]), length len[j] > 0 and
// starts at arc length s0[j].
struct PathView {
  const float* px;
  const float* py;
  const float* ux;
  const float* uy;
  const float* len;
  const float* s0;
  int segments;
};

// Path-tracking cost parameters (see aimppi::CostOptions for the formula).
struct TrackingParams {
  float w_lateral, w_heading, w_speed;
  float w_accel, w_steering_rate, w_steering;
  float w_accel_change, w_steering_rate_change;
  float w_terminal_lateral, w_terminal_heading, w_terminal_speed;
  float target_speed;  // m/s
  float prev_accel;    // control applied in the previous cycle (for the change terms)
  float prev_steering_rate;
  float s_init;      // arc length of the projection of the initial state
  float resolution;  // m, nominal segment length of the path
  int window_back;   // segments searched behind the block's least progress
  int window_ahead;  // segments searched beyond the block's largest progress
};

// Per-sample cost accumulators of a block, each [n].
struct CostRows {
  float* tracking;  // lateral + heading
  float* speed;
  float* effort;  // control magnitude and change terms
  float* terminal;
};

// Footprints for the collision risk: each vehicle is a union of circles of
// one radius centred on its heading axis at the given longitudinal offsets
// from its reference point (m; ego: rear axle, agents: box centre).
//
// Accuracy of the risk path: with d the float distance between the centres
// of the nearest circle pair and R = ego_radius + agent_radius (float), the
// kernels form the rim offset t = (d - R) / sigma from d - R (exact in float
// near the rim) rather than as a - b from separately rounded a = d / sigma
// and b = R / sigma, whose rounding (b * 6e-8 each) moved P by up to 4e-6 at
// large b. Over the domain b = R / sigma in (0, kDiskMaxB], any d >= 0, P
// then matches 1 - Q1(d / sigma, R / sigma) evaluated in double from the
// same (d, R, sigma) to 1e-6 absolute (tests/kernels/test_risk.cpp,
// RiskPath*), with or without the table.
inline constexpr double kDiskMaxB = 200.0;

struct RiskGeometry {
  static constexpr int kMaxCircles = 4;
  int ego_circles = 3;
  float ego_offsets[kMaxCircles] = {};
  float ego_radius = 1.2f;
  int agent_circles = 3;
  float agent_offsets[kMaxCircles] = {};
  float agent_radius = 1.2f;
  // m, isotropic position std of every mixture component (the planner sets
  // RiskOptions::sigma). Double: the table's b = R / sigma is formed from it
  // in double (a float sigma alone would move b by up to b * 6e-8).
  double sigma = 1.0;
  // Optional table of the disk probability at b = R / sigma over the rim
  // offset t = a - b (units of sigma): table[table_rim + j] = P(b + j /
  // table_inv_step, b) for integer j, linearly interpolated; t below the
  // first entry takes the first (P within 1e-9 of 1 there), t beyond the
  // last gives 0. Built with build_disk_table. Null: the exact quadrature
  // per component. The geometry is fixed per planner, so the table is built
  // once at setup and replaces a 20-node quadrature by two loads and a lerp.
  const float* table = nullptr;
  int table_size = 0;
  int table_rim = 0;  // index of t = 0
  float table_inv_step = 0.0f;
};

// Layout of the table for radius b (units of sigma, b > 0) at `per_sigma`
// entries per sigma: t from -(min(b, 6.5) + 1 / per_sigma) (a = 0, or deep
// inside where P is 1 to 1e-9) to 6.5 + 1 / per_sigma, where P is below
// 1e-9; the last entry is 0.
int disk_table_rim(double b, int per_sigma);
int disk_table_size(double b, int per_sigma);
// Fills table[0 .. size) (size = disk_table_size) from the double-precision
// reference. Linear interpolation errs by at most max|P''| / (8 per_sigma^2)
// (tests/kernels/test_risk.cpp measures it: below 3e-7 at 512 per sigma).
void build_disk_table(double b, int per_sigma, float* table, int size);
// Points g at a table of its own b = R / sigma at `per_sigma` entries per
// sigma, built into `table` (resized here: setup only, not per cycle).
void tabulate_disk(RiskGeometry& g, int per_sigma, std::vector<float>& table);

struct WeightsSummary {
  float min_cost = 0.0f;    // rho
  float normalizer = 0.0f;  // eta = sum exp(-(S - rho)/beta)
  float ess = 0.0f;         // 1 / sum w^2
};

struct KernelTable {
  const char* isa;  // cpu::name(): "scalar", "sse2", "avx2", "avx512"

  // Standard normal pairs from Philox4x32-10 (Random123), keyed by
  // key = {seed low, seed high}, counter = {step, first_sample + i, cycle low,
  // cycle high}. The first two 32-bit outputs r0, r1 give, by Box-Muller,
  //   u0 = ((r0 >> 8) + 1) * 2^-24 in (0, 1],  u1 = (r1 >> 8) * 2^-24 in [0, 1),
  //   z0[i] = sqrt(-2 ln u0) cos(2 pi u1),  z1[i] = sqrt(-2 ln u0) sin(2 pi u1).
  // If bits0/bits1 are non-null they receive r0 and r1 (for exact tests).
  void (*gaussian_noise)(std::uint64_t seed, std::uint64_t cycle, std::uint32_t step,
                         std::uint32_t first_sample, int n, float* z0, float* z1,
                         std::uint32_t* bits0, std::uint32_t* bits1);

  // Rolls out n samples over `steps` steps of the bicycle model
  // (aimppi/dynamics.hpp). Row 0 of `states` is set to init = {x, y, heading,
  // speed, steering}; for k in [0, steps) the controls accel[k*stride+i],
  // steering_rate[k*stride+i] are clamped and replaced by the effective
  // controls, and row k+1 is written.
  void (*rollout)(const BicycleParams& p, const float init[5], float* accel, float* steering_rate,
                  StateRows states, int n, int steps, int stride);

  // For each point i in [0, n), the nearest point on segments [lo, hi) of
  // `path` (projection clamped to each segment; ties go to the lowest j):
  // squared distance d2[i], the chosen segment's direction (ux[i], uy[i]) and
  // the arc length s[i] of the nearest point. lo < hi is required.
  void (*polyline_distance)(const PathView& path, int lo, int hi, const float* x, const float* y,
                            int n, float* d2, float* ux, float* uy, float* s);

  // Path-tracking cost of n rolled-out samples (steps 1..steps). At step k the
  // segments searched are the same for the whole block:
  //   lo = floor(min_i s_{k-1}(i) / resolution) - window_back,
  //   hi = floor(max_i s_{k-1}(i) / resolution) + window_ahead + 1, clipped to [0, segments],
  // with s_0 = s_init, so scalar and SIMD variants search the same segments.
  // scratch_s needs n floats. Writes (does not accumulate) the four CostRows.
  void (*tracking_cost)(const TrackingParams& p, const PathView& path, ConstStateRows states,
                        const float* accel, const float* steering_rate, int n, int steps,
                        int stride, float* scratch_s, CostRows out);

  // w[i] = exp(-(cost[i] - rho) / temperature) / eta with rho = min cost.
  // n >= 1; non-finite costs get weight 0 (if all are non-finite, w is
  // uniform). Returns rho, eta and the effective sample size.
  WeightsSummary (*importance_weights)(const float* cost, int n, float temperature, float* w);

  // out[r] = sum_i w[i] * rows[r * stride + i] for r in [0, row_count).
  void (*weighted_sum)(const float* w, const float* rows, int n, int row_count, int stride,
                       float* out);

  // p[i] = P(|X - c| <= R) for X ~ N(mu, sigma^2 I) in the plane, with
  // a[i] = |mu - c| / sigma and b[i] = R / sigma: p = 1 - Q1(a, b) (Marcum Q
  // of order 1), at the float a and b given. Accurate to 1e-6 absolute for
  // a, b in [0, 200] (tested against Boost's non-central chi-squared CDF);
  // a NaN input gives NaN, b <= 0 gives 0, negative a is taken as |a|.
  // mixture_risk does not call it: it integrates from the rim offset.
  void (*disk_probability)(const float* a, const float* b, int n, float* p);

  // Collision probability of n ego poses (lanes: ex, ey, and the heading as
  // cos ec / sin es) with one agent at the same instant whose reference
  // point follows a mixture of `hyps` isotropic Gaussians N(mu_b, sigma^2 I)
  // with weights w[b] (summing to 1) and headings (ac[b], as[b]):
  //   p[i] = sum_b w[b] P_b(i),
  // P_b(i) = the component's probability of the Minkowski sum of the two
  // circle unions. Union rule: the Minkowski sum of two unions is the union
  // of the pairwise disks (radius ego_radius + agent_radius); its probability
  // is taken as that of the pair disk nearest the mean (the largest single-
  // disk probability: a lower bound, exact for one circle each; its error
  // against Monte Carlo is measured in tests/kernels/test_risk.cpp).
  // Also survival[i] *= (1 - p[i]), so that after every agent the joint
  // probability is 1 - survival (independence across agents).
  void (*mixture_risk)(const RiskGeometry& g, const float* ex, const float* ey, const float* ec,
                       const float* es, int n, const float* ax, const float* ay, const float* ac,
                       const float* as, const float* w, int hyps, float* p, float* survival);
};

// The scalar reference variants.
const KernelTable& scalar_kernels();

// The best variant compiled in and supported by this CPU (chosen once).
const KernelTable& best_kernels();

// A variant by name (cpu::name(): "scalar", "sse2", "avx2", "avx512"), or nullptr when it
// is not compiled in or this CPU lacks the instructions.
const KernelTable* find_kernels(std::string_view isa);

// Every variant usable on this CPU, scalar first (for tests and benchmarks).
std::vector<const KernelTable*> usable_kernels();

}  // namespace aimppi::kernels
