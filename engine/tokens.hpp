// Motion tokens (docs/model_spec.md §2): the vocabulary, pose reconstruction
// and rolling matching. Used by the sampler, and by the planner to tokenise
// agent histories and the ego's candidate trajectories.
//
// Units: metres, radians, one token = 0.5 s = 5 steps of 0.1 s. A token's
// poses are in the frame of its start pose (x forward, y left).
//
// Thread-safety: a Vocabulary is immutable after create(); all functions are
// pure and allocation-free except create() and tokenize()'s output checks.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "aimppi/status.hpp"
#include "aimppi/time_grid.hpp"

namespace aimppi::engine {

struct Pose {
  float x = 0.0f;
  float y = 0.0f;
  float heading = 0.0f;
};

// Wraps an angle to [-pi, pi).
float wrap_angle(float a);

class Vocabulary {
 public:
  static constexpr int kPoses = kStepsPerToken;  // one pose per 0.1 s step

  // poses: [size, 5, 3] (x, y, heading at 0.1 .. 0.5 s); box_length/width:
  // the nominal box of the contours (spec §1 "token_box").
  static Status create(const float* poses, int size, float box_length, float box_width,
                       Vocabulary* out);

  int size() const { return size_; }
  float box_length() const { return box_length_; }
  float box_width() const { return box_width_; }
  // Pose j in [0, 5) of token k, in the token's start frame.
  Pose pose(int k, int j) const {
    const float* p = &poses_[(static_cast<std::size_t>(k) * kPoses + j) * 3];
    return {p[0], p[1], p[2]};
  }
  Pose end_pose(int k) const { return pose(k, kPoses - 1); }
  // End contour of token k in its start frame: corners FL, FR, BR, BL as
  // x0 y0 x1 y1 x2 y2 x3 y3.
  const float* end_contour(int k) const { return &contours_[static_cast<std::size_t>(k) * 8]; }
  // Coordinate c (x0 y0 .. x3 y3 as above) of every token's end contour,
  // [size] (the matcher reads four tokens at a time).
  const float* end_contour_coord(int c) const {
    return &coords_[static_cast<std::size_t>(c) * size_];
  }

 private:
  int size_ = 0;
  float box_length_ = 4.8f, box_width_ = 2.0f;
  std::vector<float> poses_;     // [size, 5, 3]
  std::vector<float> contours_;  // [size, 8]
  std::vector<float> coords_;    // [8, size]: contours_ transposed
};

// Pose reached from `start` by pose j of token k (spec §2 "Pose from a token").
Pose token_pose(const Vocabulary& v, Pose start, int k, int j);
inline Pose apply_token(const Vocabulary& v, Pose start, int k) {
  return token_pose(v, start, k, Vocabulary::kPoses - 1);
}

// Corners FL, FR, BR, BL of a box of the given size centred at `p`.
void box_contour(Pose p, float length, float width, float out[8]);

// Summed corner distance between token k placed at `current` and the box at
// `target` (the rolling matcher's cost): each corner's distance is
// float(sqrt(double(dx)^2 + double(dy)^2)) of the float offsets (glibc's
// hypotf, bit for bit), summed in float corner by corner.
float contour_distance(const Vocabulary& v, Pose current, int k, Pose target);

// The token whose end contour placed at `current` is nearest (summed corner
// distance) to the box at `target`; ties go to the lowest index.
int match_token(const Vocabulary& v, Pose current, Pose target);

// Rolling matching of a trajectory sampled every 0.1 s (spec §2):
// trajectory[i] with valid[i] for i in [0, n). Token boundaries are at
// samples first, first + 5, ...; `tokens` (capacity = its size) receives
// floor((n - 1 - first) / 5) tokens at most, written into the spans.
// For token t (boundary first+5t -> first+5(t+1)): token_valid[t] is 1 when
// both boundary samples are valid; the matcher starts from the observed pose
// at the first valid boundary and continues from each chosen token's
// reconstructed end pose; after an invalid step it restarts from the
// observed pose. reconstructed[t] is the reconstructed pose at the end of
// token t (the observed pose where token_valid[t] is 0 and that pose is
// valid). Returns the token count in *count.
Status tokenize(const Vocabulary& v, std::span<const Pose> trajectory,
                std::span<const std::uint8_t> valid, int first, std::span<int> tokens,
                std::span<Pose> reconstructed, std::span<std::uint8_t> token_valid, int* count);

// Teacher forcing of a prescribed trajectory given at token boundaries:
// from `start`, for t in [0, n) choose tokens[t] = match_token(current,
// targets[t]) and continue from its reconstructed end pose (ends[t]).
void match_trajectory(const Vocabulary& v, Pose start, const Pose* targets, int n, int* tokens,
                      Pose* ends);

}  // namespace aimppi::engine
