#include "engine/tokens.hpp"

#include <cmath>
#include <numbers>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace aimppi::engine {

float wrap_angle(float a) {
  constexpr float kPi = std::numbers::pi_v<float>;
  if (a >= -kPi && a < kPi) return a;
  float r = std::fmod(a + kPi, 2.0f * kPi);
  if (r < 0.0f) r += 2.0f * kPi;
  return r - kPi;
}

void box_contour(Pose p, float length, float width, float out[8]) {
  const float c = std::cos(p.heading), s = std::sin(p.heading);
  const float hl = 0.5f * length, hw = 0.5f * width;
  // FL, FR, BR, BL in the box frame.
  const float bx[4] = {hl, hl, -hl, -hl};
  const float by[4] = {hw, -hw, -hw, hw};
  for (int i = 0; i < 4; ++i) {
    out[2 * i] = p.x + c * bx[i] - s * by[i];
    out[2 * i + 1] = p.y + s * bx[i] + c * by[i];
  }
}

Status Vocabulary::create(const float* poses, int size, float box_length, float box_width,
                          Vocabulary* out) {
  if (size < 1)
    return Status::format(StatusCode::kModelError, "vocabulary size %d: must be >= 1", size);
  if (!(box_length > 0.0f) || !(box_width > 0.0f)) {
    return Status(StatusCode::kModelError, "vocabulary token box: length and width must be > 0");
  }
  Vocabulary v;
  v.size_ = size;
  v.box_length_ = box_length;
  v.box_width_ = box_width;
  v.poses_.assign(poses, poses + static_cast<std::size_t>(size) * kPoses * 3);
  for (float p : v.poses_) {
    if (!std::isfinite(p)) return Status(StatusCode::kModelError, "vocabulary pose is not finite");
  }
  v.contours_.resize(static_cast<std::size_t>(size) * 8);
  v.coords_.resize(static_cast<std::size_t>(size) * 8);
  for (int k = 0; k < size; ++k) {
    box_contour(v.end_pose(k), box_length, box_width, &v.contours_[k * 8]);
    for (int c = 0; c < 8; ++c)
      v.coords_[static_cast<std::size_t>(c) * size + k] = v.contours_[k * 8 + c];
  }
  *out = std::move(v);
  return Status::ok();
}

Pose token_pose(const Vocabulary& v, Pose start, int k, int j) {
  const Pose t = v.pose(k, j);
  const float c = std::cos(start.heading), s = std::sin(start.heading);
  return {start.x + c * t.x - s * t.y, start.y + s * t.x + c * t.y,
          wrap_angle(start.heading + t.heading)};
}

namespace {

// The target contour expressed in the frame of `current`: distances are
// invariant under the rigid motion, so comparing it with the vocabulary's
// start-frame contours equals placing every token at `current`.
void local_target(Pose current, Pose target, float box_length, float box_width, float out[8]) {
  float w[8];
  box_contour(target, box_length, box_width, w);
  const float c = std::cos(current.heading), s = std::sin(current.heading);
  for (int i = 0; i < 4; ++i) {
    const float dx = w[2 * i] - current.x, dy = w[2 * i + 1] - current.y;
    out[2 * i] = c * dx + s * dy;
    out[2 * i + 1] = -s * dx + c * dy;
  }
}

// The corner distance of the float offsets: the squares are exact in double
// (24-bit significands square within 53 bits), the sum and the root round
// once each, then the conversion to float. glibc's hypotf computes the same
// (the same bits on 150 M random pairs; Tokens.MatchingIsThePlainLoopOfHypot),
// without the call.
inline float corner_distance(float dx, float dy) {
  const double x = dx, y = dy;
  return static_cast<float>(std::sqrt(x * x + y * y));
}

float summed_distance(const float* a, const float* b) {
  float sum = 0.0f;
  for (int i = 0; i < 4; ++i)
    sum += corner_distance(a[2 * i] - b[2 * i], a[2 * i + 1] - b[2 * i + 1]);
  return sum;
}

#if defined(__SSE2__)
// Four tokens' corner distance: the same operations as corner_distance on
// two lanes of doubles at a time (SSE2, the x86-64 baseline: no fused
// multiply-add can enter).
inline __m128 corner_distance4(__m128 dx, __m128 dy) {
  const __m128d xl = _mm_cvtps_pd(dx), yl = _mm_cvtps_pd(dy);
  const __m128d xh = _mm_cvtps_pd(_mm_movehl_ps(dx, dx)), yh = _mm_cvtps_pd(_mm_movehl_ps(dy, dy));
  const __m128d sl = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(xl, xl), _mm_mul_pd(yl, yl)));
  const __m128d sh = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(xh, xh), _mm_mul_pd(yh, yh)));
  return _mm_movelh_ps(_mm_cvtpd_ps(sl), _mm_cvtpd_ps(sh));
}
#endif

}  // namespace

float contour_distance(const Vocabulary& v, Pose current, int k, Pose target) {
  float t[8];
  local_target(current, target, v.box_length(), v.box_width(), t);
  return summed_distance(v.end_contour(k), t);
}

int match_token(const Vocabulary& v, Pose current, Pose target) {
  float t[8];
  local_target(current, target, v.box_length(), v.box_width(), t);
  int best = 0;
  float best_d = summed_distance(v.end_contour(0), t);
  int k = 1;
#if defined(__SSE2__)
  // Four tokens at a time, the first minimum kept in index order as below.
  for (; k + 4 <= v.size(); k += 4) {
    __m128 sum = _mm_setzero_ps();
    for (int c = 0; c < 4; ++c) {
      const __m128 dx =
          _mm_sub_ps(_mm_loadu_ps(v.end_contour_coord(2 * c) + k), _mm_set1_ps(t[2 * c]));
      const __m128 dy =
          _mm_sub_ps(_mm_loadu_ps(v.end_contour_coord(2 * c + 1) + k), _mm_set1_ps(t[2 * c + 1]));
      sum = _mm_add_ps(sum, corner_distance4(dx, dy));
    }
    alignas(16) float d[4];
    _mm_store_ps(d, sum);
    for (int l = 0; l < 4; ++l) {
      if (d[l] < best_d) {
        best_d = d[l];
        best = k + l;
      }
    }
  }
#endif
  for (; k < v.size(); ++k) {
    const float d = summed_distance(v.end_contour(k), t);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

void match_trajectory(const Vocabulary& v, Pose start, const Pose* targets, int n, int* tokens,
                      Pose* ends) {
  Pose cur = start;
  for (int t = 0; t < n; ++t) {
    tokens[t] = match_token(v, cur, targets[t]);
    cur = apply_token(v, cur, tokens[t]);
    ends[t] = cur;
  }
}

Status tokenize(const Vocabulary& v, std::span<const Pose> trajectory,
                std::span<const std::uint8_t> valid, int first, std::span<int> tokens,
                std::span<Pose> reconstructed, std::span<std::uint8_t> token_valid, int* count) {
  *count = 0;
  const int n = static_cast<int>(trajectory.size());
  if (valid.size() != trajectory.size()) {
    return Status(StatusCode::kInvalidInput, "tokenize: valid and trajectory differ in size");
  }
  if (first < 0 || first >= n) {
    return Status::format(StatusCode::kInvalidInput, "tokenize: first = %d outside [0, %d)", first,
                          n);
  }
  const int steps = (n - 1 - first) / kStepsPerToken;
  if (static_cast<int>(tokens.size()) < steps || static_cast<int>(reconstructed.size()) < steps ||
      static_cast<int>(token_valid.size()) < steps) {
    return Status::format(StatusCode::kOversizedInput,
                          "tokenize: %d token steps exceed the output capacity", steps);
  }
  bool have = valid[first] != 0;
  Pose cur = trajectory[first];
  for (int t = 0; t < steps; ++t) {
    const int e = first + kStepsPerToken * (t + 1);
    if (have && valid[e]) {
      tokens[t] = match_token(v, cur, trajectory[e]);
      cur = apply_token(v, cur, tokens[t]);
      token_valid[t] = 1;
    } else {
      tokens[t] = 0;
      token_valid[t] = 0;
      cur = trajectory[e];
    }
    have = valid[e] != 0;
    reconstructed[t] = cur;
  }
  *count = steps;
  return Status::ok();
}

}  // namespace aimppi::engine
