// The predictor's weights: architecture (docs/model_spec.md §1), the table of
// tensors it implies, and a validating loader of the safetensors model file.
//
// Tensor names are those of the PyTorch module's state_dict() (spec §9,
// python/aimppi/model/model.py); expected_tensors() is the single place in
// C++ that lists them:
//
//   token_table.weight [V,d]     ego_table.weight [2,d]     type_table.weight [4,d]
//   motion_in.{weight [d,3], bias [d]}     motion_out.{weight [d,d], bias [d]}
//   map_in.{weight [d,4], bias [d]}        map_out.{weight [d,d], bias [d]}
//   edge.{weight [eh,6], bias [eh]}
//   layers.<l>.<block>.ln_dst.{weight,bias} [d]          block in temporal, map, agent
//   layers.<l>.map.ln_src.{weight,bias} [d]              (map block only)
//   layers.<l>.<block>.{wq,wk,wv,wo}.{weight [d,d], bias [d]}
//   layers.<l>.<block>.{wke,wve}.weight [d,eh]           (no bias)
//   layers.<l>.<block>.wg.{weight [d,2d], bias [d]}      (input [agg ; xn])
//   layers.<l>.ffn_ln.{weight,bias} [d]
//   layers.<l>.ffn_in.{weight [ffn,d], bias [ffn]}  layers.<l>.ffn_out.{weight [d,ffn], bias [d]}
//   head_ln.{weight,bias} [d]    head.{weight [V,d], bias [V]}
//   vocab.poses [V,5,3]
//
// Every tensor must be F32 with exactly its shape and finite values; a
// missing, extra, mis-shaped or mis-typed tensor is refused with a Status
// (kModelError) naming it. Weights are copied into one 64-byte aligned buffer
// (the file's offsets need not be aligned), each tensor starting on a 64-byte
// boundary, in PyTorch's row-major layout.
//
// Thread-safety: a loaded Model is immutable; any number of threads may read
// it. It is movable, not copyable (the views point into its own storage).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "aimppi/status.hpp"
#include "aimppi/time_grid.hpp"
#include "engine/safetensors.hpp"
#include "kernels/aligned.hpp"

namespace aimppi::engine {

inline constexpr const char* kModelFormat = "aimppi-garpm";
inline constexpr const char* kModelFormatVersion = "1";
inline constexpr int kLaneTypes = 4;     // main, ramp, turn, oncoming
inline constexpr int kEdgeFeatures = 6;  // spec §5
inline constexpr int kMapFeatures = 4;   // spec §3
inline constexpr int kMotionFeatures = 3;

// Hyper-parameters of spec §1 (the metadata's "arch" JSON, same key names).
struct ModelArch {
  int d = 64;
  int heads = 4;
  int layers = 2;
  int ffn = 128;
  int edge_hidden = 16;
  int vocab = 0;
  int map_neighbours = 8;
  int agent_neighbours = 6;
  int window = 4;
  float map_radius = 40.0f;       // m
  float agent_radius = 50.0f;     // m
  float token_box_length = 4.8f;  // m, "token_box"[0]
  float token_box_width = 2.0f;   // m, "token_box"[1]

  int head_dim() const { return d / heads; }
  // Checks the constraints (positive sizes, d divisible by heads, ...),
  // naming the field. Sizes are capped to keep buffers and messages sane.
  Status validate() const;
};

// Parses the "arch" metadata JSON (every key of spec §1 is required; unknown
// keys are ignored) and validates it.
Status parse_arch(const std::string& json_text, ModelArch* out);

// What the predictor saw in training (the metadata's "training_ranges" JSON,
// written by python/aimppi/model/ranges.py), against which the planner checks
// each scene (docs/planner.md, "Outside the training ranges"). Measured over
// every 0.1 s step of the training split; positions as the planner sees them:
// the ego's state (rear axle), the agents' box centres.
struct TrainingRanges {
  bool present = false;         // false: the file has no ranges (older models)
  int version = 1;              // of the JSON layout; this engine reads 1
  double agent_radius = 0.0;    // m, > 0: the radius the agent figures were measured in
  double agent_speed_lo = 0.0;  // m/s, the other vehicles' speeds within agent_radius
  double agent_speed_hi = 0.0;  //   [lo, hi]
  double ego_speed_lo = 0.0;    // m/s, the ego's speeds [lo, hi]
  double ego_speed_hi = 0.0;
  double agent_distance_max = 0.0;  // m, largest ego-agent distance within agent_radius
  double agent_gap_min = 0.0;       // m, agent to the nearest other agent: 0.1 % quantile
  int agents_max = 0;               // most agents within agent_radius at one step
};

// Parses and checks the "training_ranges" JSON: "version" 1, every field
// present, finite and >= 0 (agent_radius > 0), each [lo, hi] with lo <= hi;
// unknown keys are ignored. Failures are kModelError naming the key and the
// field. On success out->present is true.
Status parse_training_ranges(const std::string& json_text, TrainingRanges* out);

struct TensorSpec {
  std::string name;
  std::vector<std::int64_t> shape;
};

// Every tensor a model of this architecture has, in a fixed order.
std::vector<TensorSpec> expected_tensors(const ModelArch& arch);

// Views of one attention block's weights (PyTorch layout: Linear(a->b)
// weight is [b, a] row-major). ln_src is null for temporal and agent blocks.
struct BlockWeights {
  const float *ln_dst_w, *ln_dst_b, *ln_src_w, *ln_src_b;
  const float *q_w, *q_b, *k_w, *k_b, *v_w, *v_b;
  const float *ke_w, *ve_w;      // [d, eh]
  const float *gate_w, *gate_b;  // [d, 2d], [d]
  const float *out_w, *out_b;
};

struct LayerWeights {
  BlockWeights temporal, map, agent;
  const float *ffn_ln_w, *ffn_ln_b, *ffn1_w, *ffn1_b, *ffn2_w, *ffn2_b;
};

struct ModelWeights {
  const float *token_table, *ego_table, *type_table;
  const float *motion1_w, *motion1_b, *motion2_w, *motion2_b;
  const float *map1_w, *map1_b, *map2_w, *map2_b;
  const float *edge_w, *edge_b;
  std::vector<LayerWeights> layers;
  const float *head_ln_w, *head_ln_b, *head_w, *head_b;
  const float* vocab_poses;  // [V, 5, 3]: x, y, heading at 0.1 .. 0.5 s
};

class Model {
 public:
  Model() = default;
  Model(Model&&) = default;
  Model& operator=(Model&&) = default;
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  const ModelArch& arch() const { return arch_; }
  const ModelWeights& weights() const { return weights_; }
  // Metadata strings of the file ("vocab_tolerance", "training"; empty when absent).
  const std::string& vocab_tolerance() const { return vocab_tolerance_; }
  const std::string& training() const { return training_; }
  // The metadata's "training_ranges" (present = false when the file has none).
  const TrainingRanges& training_ranges() const { return training_ranges_; }
  // Number of learnt scalars (vocabulary poses excluded).
  std::int64_t parameter_count() const { return parameters_; }
  bool loaded() const { return !storage_.empty(); }

  // Validates and copies a parsed file. On failure *out is left empty.
  static Status from_file(const SafetensorsFile& file, Model* out);
  static Status from_bytes(const std::uint8_t* bytes, std::size_t size, Model* out);
  static Status load(const std::string& path, Model* out);

 private:
  ModelArch arch_;
  ModelWeights weights_{};
  std::string vocab_tolerance_, training_;
  TrainingRanges training_ranges_;
  std::int64_t parameters_ = 0;
  aimppi::detail::AlignedVector<float> storage_;
};

}  // namespace aimppi::engine
