// Test helper: a small synthetic driving scene (three lanes and a ramp,
// agents at constant speeds) in the sampler's input format.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "engine/map_tokens.hpp"
#include "engine/sampler.hpp"
#include "engine/tokens.hpp"

namespace aimppi::engine::test {

struct TestScene {
  int agents = 0;
  std::vector<std::int32_t> tokens;
  std::vector<Pose> poses;
  std::vector<std::uint8_t> valid;
  std::vector<MapSegment> map;
  std::vector<Pose> ego_plan;

  SamplerInput input(std::uint64_t seed) const {
    SamplerInput in;
    in.agents = agents;
    in.history_tokens = tokens;
    in.history_poses = poses;
    in.history_valid = valid;
    in.map = map;
    in.ego_plan = ego_plan;
    in.seed = seed;
    return in;
  }
};

inline std::vector<MapSegment> test_map(int max_segments) {
  std::vector<MapSegment> out(static_cast<std::size_t>(max_segments));
  int count = 0;
  for (int lane = 0; lane < 3; ++lane) {
    const double x[2] = {-60.0, 140.0}, y[2] = {3.5 * (lane - 1), 3.5 * (lane - 1)};
    (void)segment_polyline(x, y, 2, lane == 2 ? 3 : 0, 0.0, 0.0, out, &count);
  }
  std::vector<double> rx, ry;
  for (int i = 0; i <= 40; ++i) {
    rx.push_back(-40.0 + 2.0 * i);
    ry.push_back(-30.0 + 26.5 * (1.0 - std::exp(-0.05 * i)));
  }
  (void)segment_polyline(rx.data(), ry.data(), static_cast<int>(rx.size()), 1, 0.0, 0.0, out,
                         &count);
  out.resize(count);
  return out;
}

// `agents` vehicles (ego first) over `history` token steps; agent `invalid`
// (if >= 1) is missing at the first history step (a late appearance).
inline TestScene make_scene(const Vocabulary& v, int agents, int history, int future, int groups,
                            std::uint32_t seed, int invalid = -1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(-30.0f, 60.0f), us(4.0f, 14.0f);
  std::uniform_int_distribution<int> ul(0, 2);
  TestScene s;
  s.agents = agents;
  s.map = test_map(256);
  std::vector<Pose> start(agents);
  std::vector<float> speed(agents);
  for (int a = 0; a < agents; ++a) {
    start[a] =
        a == 0 ? Pose{0.0f, 0.0f, 0.0f} : Pose{ux(rng), 3.5f * (ul(rng) - 1), 0.02f * (a % 3 - 1)};
    speed[a] = us(rng);
  }
  for (int t = 0; t < history; ++t) {
    for (int a = 0; a < agents; ++a) {
      const float dt = 0.5f * (t - history + 1);
      auto at = [&](float tt) {
        return Pose{start[a].x + speed[a] * tt * std::cos(start[a].heading),
                    start[a].y + speed[a] * tt * std::sin(start[a].heading), start[a].heading};
      };
      const Pose p = at(dt);
      s.poses.push_back(p);
      s.tokens.push_back(match_token(v, at(dt - 0.5f), p));
      s.valid.push_back(a == invalid && t == 0 ? 0 : 1);
    }
  }
  for (int g = 0; g < groups; ++g) {
    const float vg = 4.0f + 1.5f * g, lat = 0.3f * (g % 3 - 1);
    for (int k = 0; k < future; ++k) {
      const float t = 0.5f * (k + 1);
      s.ego_plan.push_back({vg * t, lat * t, std::atan2(lat, vg)});
    }
  }
  return s;
}

}  // namespace aimppi::engine::test
