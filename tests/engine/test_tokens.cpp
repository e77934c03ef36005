// Motion tokens (pose reconstruction, rolling matching) and map segments.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

#include "engine/map_tokens.hpp"
#include "engine/tokens.hpp"
#include "support/model_writer.hpp"

namespace aimppi::engine {
namespace {

Vocabulary vocab(int n = 64) {
  const std::vector<float> p = test::test_vocab(n, 3);
  Vocabulary v;
  EXPECT_TRUE(Vocabulary::create(p.data(), n, 4.8f, 2.0f, &v).is_ok());
  return v;
}

TEST(Tokens, WrapAngle) {
  constexpr float kPi = std::numbers::pi_v<float>;
  EXPECT_FLOAT_EQ(wrap_angle(0.5f), 0.5f);
  EXPECT_NEAR(wrap_angle(3 * kPi / 2), -kPi / 2, 1e-6);
  EXPECT_NEAR(wrap_angle(-3 * kPi / 2), kPi / 2, 1e-6);
  EXPECT_NEAR(wrap_angle(kPi), -kPi, 1e-6);
  EXPECT_GE(wrap_angle(-kPi), -kPi);
}

TEST(Tokens, ContourCorners) {
  float c[8];
  box_contour({1.0f, 2.0f, std::numbers::pi_v<float> / 2}, 4.8f, 2.0f, c);
  // Heading +y: front-left is at (x - 1, y + 2.4).
  EXPECT_NEAR(c[0], 0.0f, 1e-5);
  EXPECT_NEAR(c[1], 4.4f, 1e-5);
  EXPECT_NEAR(c[6], 0.0f, 1e-5);  // back-left
  EXPECT_NEAR(c[7], -0.4f, 1e-5);
}

TEST(Tokens, RoundTrip) {
  const Vocabulary v = vocab();
  const Pose start{3.0f, -2.0f, 0.7f};
  for (int k = 0; k < v.size(); ++k) {
    const Pose end = apply_token(v, start, k);
    // Token 0 stands still; every token's own end pose matches itself.
    EXPECT_EQ(match_token(v, start, end), k) << k;
    EXPECT_NEAR(contour_distance(v, start, k, end), 0.0f, 1e-4);
    const Pose mid = token_pose(v, start, k, 2);
    const Pose local = v.pose(k, 2);
    EXPECT_NEAR(std::hypot(mid.x - start.x, mid.y - start.y), std::hypot(local.x, local.y), 1e-4);
  }
  EXPECT_EQ(match_token(v, start, start), 0);
}

TEST(Tokens, TiesGoToTheLowestIndex) {
  std::vector<float> p = test::test_vocab(8, 4);
  for (int j = 0; j < 15; ++j) p[5 * 15 + j] = p[2 * 15 + j];  // token 5 == token 2
  Vocabulary v;
  ASSERT_TRUE(Vocabulary::create(p.data(), 8, 4.8f, 2.0f, &v).is_ok());
  EXPECT_EQ(match_token(v, {}, apply_token(v, {}, 5)), 2);
}

// The matcher (four tokens at a time where SSE2 is there) against a plain
// loop of libm's hypotf over random poses and vocabulary sizes that leave
// every remainder of four: the same token, and the same distances as
// contour_distance, bit for bit. A tie planted in the vectorised part goes
// to the lower index.
TEST(Tokens, MatchingIsThePlainLoopOfHypot) {
  std::mt19937 g(5);
  std::uniform_real_distribution<float> u(-30.0f, 30.0f), h(-3.2f, 3.2f);
  for (int n : {1, 2, 5, 8, 63, 130}) {
    const Vocabulary v = vocab(n);
    for (int trial = 0; trial < 200; ++trial) {
      const Pose cur{u(g), u(g), h(g)};
      const Pose target = trial % 2 == 0 ? Pose{cur.x + 0.1f * u(g), cur.y + 0.1f * u(g), h(g)}
                                         : Pose{u(g), u(g), h(g)};
      float t[8], w[8];
      box_contour(target, v.box_length(), v.box_width(), w);
      const float c = std::cos(cur.heading), s = std::sin(cur.heading);
      for (int i = 0; i < 4; ++i) {
        const float dx = w[2 * i] - cur.x, dy = w[2 * i + 1] - cur.y;
        t[2 * i] = c * dx + s * dy;
        t[2 * i + 1] = -s * dx + c * dy;
      }
      int best = 0;
      float best_d = 0.0f;
      for (int k = 0; k < n; ++k) {
        const float* e = v.end_contour(k);
        float d = 0.0f;
        for (int i = 0; i < 4; ++i) d += hypotf(e[2 * i] - t[2 * i], e[2 * i + 1] - t[2 * i + 1]);
        const float got = contour_distance(v, cur, k, target);
        ASSERT_EQ(std::memcmp(&got, &d, sizeof(d)), 0) << n << " " << k;
        if (k == 0 || d < best_d) {
          best_d = d;
          best = k;
        }
      }
      ASSERT_EQ(match_token(v, cur, target), best) << n << " trial " << trial;
    }
  }
  std::vector<float> p = test::test_vocab(12, 4);
  for (int j = 0; j < 15; ++j) p[7 * 15 + j] = p[6 * 15 + j];  // token 7 == token 6
  Vocabulary v;
  ASSERT_TRUE(Vocabulary::create(p.data(), 12, 4.8f, 2.0f, &v).is_ok());
  EXPECT_EQ(match_token(v, {}, apply_token(v, {}, 7)), 6);
}

TEST(Tokens, RollingMatchingDoesNotAccumulateError) {
  const Vocabulary v = vocab(128);
  // A circle at 10 m/s: 0.1 s samples over 4 s.
  std::vector<Pose> traj;
  std::vector<std::uint8_t> valid;
  for (int i = 0; i <= 40; ++i) {
    const float t = 0.1f * i, r = 40.0f, w = 10.0f / r;
    traj.push_back({r * std::sin(w * t), r * (1 - std::cos(w * t)), w * t});
    valid.push_back(1);
  }
  std::vector<int> tok(8);
  std::vector<Pose> rec(8);
  std::vector<std::uint8_t> ok(8);
  int n = 0;
  ASSERT_TRUE(tokenize(v, traj, valid, 0, tok, rec, ok, &n).is_ok());
  EXPECT_EQ(n, 8);
  for (int t = 0; t < n; ++t) {
    EXPECT_TRUE(ok[t]);
    const Pose obs = traj[5 * (t + 1)];
    // Each boundary is within one token's quantisation of the observation.
    EXPECT_LT(std::hypot(rec[t].x - obs.x, rec[t].y - obs.y), 1.5f) << t;
  }
  // An invalid boundary: no token there, restart from the observation.
  valid[10] = 0;
  ASSERT_TRUE(tokenize(v, traj, valid, 0, tok, rec, ok, &n).is_ok());
  EXPECT_TRUE(ok[0]);
  EXPECT_FALSE(ok[1]);
  EXPECT_FALSE(ok[2]);
  EXPECT_TRUE(ok[3]);
  EXPECT_FLOAT_EQ(rec[2].x, traj[15].x);
  // Output too small.
  std::vector<int> small(2);
  EXPECT_EQ(tokenize(v, traj, valid, 0, small, rec, ok, &n).code(), StatusCode::kOversizedInput);
}

TEST(Tokens, MatchTrajectoryFollowsPlan) {
  const Vocabulary v = vocab(128);
  std::vector<Pose> plan;
  for (int s = 0; s < 8; ++s) plan.push_back({5.0f * (s + 1), 0.0f, 0.0f});
  std::vector<int> tok(8);
  std::vector<Pose> ends(8);
  match_trajectory(v, {}, plan.data(), 8, tok.data(), ends.data());
  for (int s = 0; s < 8; ++s) EXPECT_LT(std::abs(ends[s].x - plan[s].x), 1.5f);
}

TEST(MapTokens, StraightLaneSegments) {
  // 12.2 m: resampled 0 .. 12.0 (25 points): two 5 m segments and a 2 m tail.
  const double x[2] = {0.0, 12.2}, y[2] = {1.0, 1.0};
  std::vector<MapSegment> out(8);
  int n = 0;
  ASSERT_TRUE(segment_polyline(x, y, 2, 1, 0.0, 1.0, out, &n).is_ok());
  ASSERT_EQ(n, 3);
  EXPECT_FLOAT_EQ(out[0].x, 0.0f);
  EXPECT_FLOAT_EQ(out[0].y, 0.0f);  // origin shift
  EXPECT_FLOAT_EQ(out[1].x, 5.0f);
  EXPECT_FLOAT_EQ(out[0].mid_x, 2.5f);
  EXPECT_FLOAT_EQ(out[0].features[0], 2.5f);
  EXPECT_FLOAT_EQ(out[0].features[2], 5.0f);
  EXPECT_FLOAT_EQ(out[2].x, 10.0f);
  EXPECT_FLOAT_EQ(out[2].features[2], 2.0f);  // last point at 12.0
  EXPECT_FLOAT_EQ(out[2].features[0], 1.0f);  // 5 points 10..12 m: middle index 2 = 11 m
  EXPECT_EQ(out[2].type, 1);
  // A 1 m tail is dropped.
  const double x2[2] = {0.0, 11.2};
  n = 0;
  ASSERT_TRUE(segment_polyline(x2, y, 2, 0, 0.0, 0.0, out, &n).is_ok());
  EXPECT_EQ(n, 2);
}

TEST(MapTokens, CurvedLaneFrameFeatures) {
  // A quarter circle of radius 10: chord heading of the first 5 m segment.
  std::vector<double> x, y;
  for (int i = 0; i <= 200; ++i) {
    const double a = std::numbers::pi / 2 * i / 200.0;
    x.push_back(10.0 * std::sin(a));
    y.push_back(10.0 * (1.0 - std::cos(a)));
  }
  std::vector<MapSegment> out(16);
  int n = 0;
  ASSERT_TRUE(segment_polyline(x.data(), y.data(), 201, 2, 0.0, 0.0, out, &n).is_ok());
  EXPECT_EQ(n, 3);  // 15.7 m: 3 segments and a 0.5 m tail dropped
  // The chord of a 5 m arc on radius 10 turns by half the arc angle.
  EXPECT_NEAR(out[0].heading, 0.25, 2e-3);
  EXPECT_NEAR(out[0].features[3], 0.0, 1e-5);  // last point on the segment's x axis
  // The arc bulges away from the centre (right of the chord) by the sagitta.
  EXPECT_NEAR(out[0].features[1], -10.0 * (1.0 - std::cos(0.25)), 2e-3);
}

TEST(MapTokens, CapacityAndBadInput) {
  const double x[2] = {0.0, 100.0}, y[2] = {0.0, 0.0};
  std::vector<MapSegment> out(5);
  int n = 0;
  EXPECT_EQ(segment_polyline(x, y, 2, 0, 0, 0, out, &n).code(), StatusCode::kOversizedInput);
  EXPECT_EQ(n, 0);
  EXPECT_EQ(segment_polyline(x, y, 2, 9, 0, 0, out, &n).code(), StatusCode::kInvalidInput);
  const double bad[2] = {0.0, NAN};
  EXPECT_EQ(segment_polyline(bad, y, 2, 0, 0, 0, out, &n).code(), StatusCode::kInvalidInput);
  Map map;
  map.lanes.push_back({1, LaneType::kRamp, 3.5, 10.0, {{0, 0}, {6, 0}}, {}});
  std::vector<MapSegment> all(4);
  ASSERT_TRUE(segment_map(map, 0, 0, all, &n).is_ok());
  EXPECT_EQ(n, 1);  // 5 m and a 1 m tail (< 1.5 m, dropped)
  EXPECT_EQ(all[0].type, 1);
}

}  // namespace
}  // namespace aimppi::engine
