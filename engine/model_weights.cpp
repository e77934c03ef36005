#include "engine/model_weights.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>

namespace aimppi::engine {
namespace {

using nlohmann::json;

// Caps that keep buffers, products and messages bounded for any file.
constexpr int kMaxWidth = 4096;
constexpr int kMaxVocab = 65536;
constexpr int kMaxLayers = 64;
constexpr int kMaxNeighbours = 256;
constexpr int kMaxWindow = 64;

Status field_error(const char* key, const char* what) {
  return Status::format(StatusCode::kModelError, "model arch '%s': %s", key, what);
}

Status read_int(const json& j, const char* key, int* out) {
  const auto it = j.find(key);
  if (it == j.end()) return field_error(key, "missing");
  if (!it->is_number_integer()) return field_error(key, "not an integer");
  const std::int64_t v = it->get<std::int64_t>();
  if (v < -1000000 || v > 1000000) return field_error(key, "out of range");
  *out = static_cast<int>(v);
  return Status::ok();
}

Status read_float(const json& j, const char* key, float* out) {
  const auto it = j.find(key);
  if (it == j.end()) return field_error(key, "missing");
  if (!it->is_number()) return field_error(key, "not a number");
  *out = it->get<float>();
  return Status::ok();
}

Status check_range(const char* key, int v, int lo, int hi) {
  if (v < lo || v > hi) {
    return Status::format(StatusCode::kModelError, "model arch '%s' = %d: must be in [%d, %d]", key,
                          v, lo, hi);
  }
  return Status::ok();
}

Status check_positive(const char* key, float v) {
  if (!(v > 0.0f) || !std::isfinite(v)) {
    return Status::format(StatusCode::kModelError, "model arch '%s' = %g: must be finite and > 0",
                          key, static_cast<double>(v));
  }
  return Status::ok();
}

std::string shape_text(const std::vector<std::int64_t>& s) {
  std::string t = "[";
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (i) t += ",";
    t += std::to_string(s[i]);
  }
  return t + "]";
}

// Assigns the view pointers in the order of expected_tensors().
class Binder {
 public:
  explicit Binder(const float* const* p) : p_(p) {}
  const float* next() { return p_[i_++]; }

 private:
  const float* const* p_;
  int i_ = 0;
};

void bind_block(Binder& b, bool has_src, BlockWeights* w) {
  w->ln_dst_w = b.next();
  w->ln_dst_b = b.next();
  w->ln_src_w = has_src ? b.next() : nullptr;
  w->ln_src_b = has_src ? b.next() : nullptr;
  w->q_w = b.next();
  w->q_b = b.next();
  w->k_w = b.next();
  w->k_b = b.next();
  w->v_w = b.next();
  w->v_b = b.next();
  w->ke_w = b.next();
  w->ve_w = b.next();
  w->gate_w = b.next();
  w->gate_b = b.next();
  w->out_w = b.next();
  w->out_b = b.next();
}

void add_block(std::vector<TensorSpec>& t, const std::string& p, bool has_src, std::int64_t d,
               std::int64_t eh) {
  t.push_back({p + ".ln_dst.weight", {d}});
  t.push_back({p + ".ln_dst.bias", {d}});
  if (has_src) {
    t.push_back({p + ".ln_src.weight", {d}});
    t.push_back({p + ".ln_src.bias", {d}});
  }
  for (const char* m : {"wq", "wk", "wv"}) {
    t.push_back({p + "." + m + ".weight", {d, d}});
    t.push_back({p + "." + m + ".bias", {d}});
  }
  t.push_back({p + ".wke.weight", {d, eh}});
  t.push_back({p + ".wve.weight", {d, eh}});
  t.push_back({p + ".wg.weight", {d, 2 * d}});
  t.push_back({p + ".wg.bias", {d}});
  t.push_back({p + ".wo.weight", {d, d}});
  t.push_back({p + ".wo.bias", {d}});
}

}  // namespace

Status ModelArch::validate() const {
  if (Status s = check_range("d", d, 1, kMaxWidth); !s) return s;
  if (Status s = check_range("heads", heads, 1, d); !s) return s;
  if (d % heads != 0) {
    return Status::format(StatusCode::kModelError, "model arch 'heads' = %d: must divide 'd' = %d",
                          heads, d);
  }
  if (Status s = check_range("layers", layers, 1, kMaxLayers); !s) return s;
  if (Status s = check_range("ffn", ffn, 1, kMaxWidth); !s) return s;
  if (Status s = check_range("edge_hidden", edge_hidden, 1, kMaxWidth); !s) return s;
  if (Status s = check_range("vocab", vocab, 1, kMaxVocab); !s) return s;
  if (Status s = check_range("map_neighbours", map_neighbours, 0, kMaxNeighbours); !s) return s;
  if (Status s = check_range("agent_neighbours", agent_neighbours, 0, kMaxNeighbours); !s) return s;
  if (Status s = check_range("window", window, 1, kMaxWindow); !s) return s;
  if (Status s = check_positive("map_radius", map_radius); !s) return s;
  if (Status s = check_positive("agent_radius", agent_radius); !s) return s;
  if (Status s = check_positive("token_box[0]", token_box_length); !s) return s;
  if (Status s = check_positive("token_box[1]", token_box_width); !s) return s;
  return Status::ok();
}

Status parse_arch(const std::string& text, ModelArch* out) {
  try {
    const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object()) {
      return Status(StatusCode::kModelError, "model metadata 'arch' is not a JSON object");
    }
    ModelArch a;
    const std::pair<const char*, int*> ints[] = {{"d", &a.d},
                                                 {"heads", &a.heads},
                                                 {"layers", &a.layers},
                                                 {"ffn", &a.ffn},
                                                 {"edge_hidden", &a.edge_hidden},
                                                 {"vocab", &a.vocab},
                                                 {"map_neighbours", &a.map_neighbours},
                                                 {"agent_neighbours", &a.agent_neighbours},
                                                 {"window", &a.window}};
    for (const auto& [key, p] : ints) {
      if (Status s = read_int(j, key, p); !s) return s;
    }
    if (Status s = read_float(j, "map_radius", &a.map_radius); !s) return s;
    if (Status s = read_float(j, "agent_radius", &a.agent_radius); !s) return s;
    const auto box = j.find("token_box");
    if (box == j.end()) return field_error("token_box", "missing");
    if (!box->is_array() || box->size() != 2 || !(*box)[0].is_number() || !(*box)[1].is_number()) {
      return field_error("token_box", "not [length, width]");
    }
    a.token_box_length = (*box)[0].get<float>();
    a.token_box_width = (*box)[1].get<float>();
    if (Status s = a.validate(); !s) return s;
    *out = a;
    return Status::ok();
  } catch (const std::exception& e) {
    return Status::format(StatusCode::kModelError, "model metadata 'arch': %s", e.what());
  }
}

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

Status ranges_error(const char* field, const std::string& what) {
  return Status::format(StatusCode::kModelError, "model metadata 'training_ranges' field '%s': %s",
                        field, what.c_str());
}

// A finite number >= 0 (> 0 when `positive`).
Status read_nonnegative(const json& j, const char* key, bool positive, double* out) {
  const auto it = j.find(key);
  if (it == j.end()) return ranges_error(key, "missing");
  if (!it->is_number()) return ranges_error(key, "not a number");
  const double v = it->get<double>();
  if (!std::isfinite(v)) return ranges_error(key, "not finite");
  if (v < 0.0 || (positive && v == 0.0)) {
    return ranges_error(key, num(v) + (positive ? ": must be > 0" : ": must be >= 0"));
  }
  *out = v;
  return Status::ok();
}

// [lo, hi], both finite and >= 0, lo <= hi.
Status read_interval(const json& j, const char* key, double* lo, double* hi) {
  const auto it = j.find(key);
  if (it == j.end()) return ranges_error(key, "missing");
  if (!it->is_array() || it->size() != 2 || !(*it)[0].is_number() || !(*it)[1].is_number()) {
    return ranges_error(key, "not [lo, hi]");
  }
  const double a = (*it)[0].get<double>(), b = (*it)[1].get<double>();
  if (!std::isfinite(a) || !std::isfinite(b)) return ranges_error(key, "not finite");
  if (a < 0.0) return ranges_error(key, "lo = " + num(a) + ": must be >= 0");
  if (a > b) {
    return ranges_error(key, "lo = " + num(a) + " > hi = " + num(b));
  }
  *lo = a;
  *hi = b;
  return Status::ok();
}

// The metadata that says what the file is: format, version, architecture.
Status read_format(const SafetensorsFile& file, ModelArch* arch) {
  const std::string* format = file.find_metadata("format");
  if (format == nullptr) {
    return Status(StatusCode::kModelError, "model metadata 'format' missing");
  }
  if (*format != kModelFormat) {
    return Status::format(StatusCode::kModelError,
                          "model metadata 'format' = '%.60s': expected '%s'", format->c_str(),
                          kModelFormat);
  }
  const std::string* version = file.find_metadata("format_version");
  if (version == nullptr) {
    return Status(StatusCode::kModelError, "model metadata 'format_version' missing");
  }
  if (*version != kModelFormatVersion) {
    return Status::format(StatusCode::kModelError,
                          "model metadata 'format_version' = '%.40s': this engine reads '%s'",
                          version->c_str(), kModelFormatVersion);
  }
  const std::string* arch_text = file.find_metadata("arch");
  if (arch_text == nullptr) return Status(StatusCode::kModelError, "model metadata 'arch' missing");
  if (Status s = parse_arch(*arch_text, arch); !s) return s;
  return Status::ok();
}

// Every tensor the architecture needs, with its dtype and shape, and no
// other; *floats: the storage they take, each padded to 16 floats.
Status match_tensors(const SafetensorsFile& file, const std::vector<TensorSpec>& specs,
                     std::vector<const TensorInfo*>* found, std::size_t* floats) {
  found->assign(specs.size(), nullptr);
  *floats = 0;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const TensorSpec& e = specs[i];
    const TensorInfo* t = file.find(e.name);
    if (t == nullptr) {
      return Status::format(StatusCode::kModelError, "model tensor '%s' %s missing", e.name.c_str(),
                            shape_text(e.shape).c_str());
    }
    if (t->dtype != DType::kF32) {
      return Status::format(StatusCode::kModelError, "model tensor '%s': dtype %.16s, expected F32",
                            e.name.c_str(), t->dtype_name.c_str());
    }
    if (t->shape != e.shape) {
      return Status::format(StatusCode::kModelError, "model tensor '%s': shape %.40s, expected %s",
                            e.name.c_str(), shape_text(t->shape).c_str(),
                            shape_text(e.shape).c_str());
    }
    (*found)[i] = t;
    *floats += (static_cast<std::size_t>(t->elements()) + 15) / 16 * 16;
  }
  if (file.tensors.size() != specs.size()) {
    for (const TensorInfo& t : file.tensors) {
      bool known = false;
      for (const TensorSpec& e : specs) known = known || e.name == t.name;
      if (!known) {
        return Status::format(StatusCode::kModelError,
                              "model tensor '%.80s' is not part of this architecture",
                              t.name.c_str());
      }
    }
    return Status(StatusCode::kModelError, "model file names a tensor twice");
  }
  return Status::ok();
}

// The weights' pointers into the copied tensors, in expected_tensors order.
void bind_weights(const std::vector<const float*>& views, const ModelArch& arch, ModelWeights& w) {
  Binder b(views.data());
  w.token_table = b.next();
  w.ego_table = b.next();
  w.type_table = b.next();
  w.motion1_w = b.next();
  w.motion1_b = b.next();
  w.motion2_w = b.next();
  w.motion2_b = b.next();
  w.map1_w = b.next();
  w.map1_b = b.next();
  w.map2_w = b.next();
  w.map2_b = b.next();
  w.edge_w = b.next();
  w.edge_b = b.next();
  w.layers.resize(arch.layers);
  for (LayerWeights& l : w.layers) {
    bind_block(b, false, &l.temporal);
    bind_block(b, true, &l.map);
    bind_block(b, false, &l.agent);
    l.ffn_ln_w = b.next();
    l.ffn_ln_b = b.next();
    l.ffn1_w = b.next();
    l.ffn1_b = b.next();
    l.ffn2_w = b.next();
    l.ffn2_b = b.next();
  }
  w.head_ln_w = b.next();
  w.head_ln_b = b.next();
  w.head_w = b.next();
  w.head_b = b.next();
  w.vocab_poses = b.next();
}

}  // namespace

Status parse_training_ranges(const std::string& text, TrainingRanges* out) {
  try {
    const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) {
      // Python's json.dumps writes NaN and Infinity for non-finite floats:
      // not JSON, so a non-finite range ends here.
      return Status(StatusCode::kModelError,
                    "model metadata 'training_ranges' is not valid JSON (NaN, Infinity or a "
                    "number beyond double are not JSON)");
    }
    if (!j.is_object()) {
      return Status(StatusCode::kModelError,
                    "model metadata 'training_ranges' is not a JSON object");
    }
    TrainingRanges r;
    const auto version = j.find("version");
    if (version == j.end()) return ranges_error("version", "missing");
    if (!version->is_number_integer() || version->get<std::int64_t>() != 1) {
      return ranges_error("version", version->dump().substr(0, 40) + ": this engine reads 1");
    }
    if (Status s = read_nonnegative(j, "agent_radius", true, &r.agent_radius); !s) return s;
    if (Status s = read_interval(j, "agent_speed", &r.agent_speed_lo, &r.agent_speed_hi); !s) {
      return s;
    }
    if (Status s = read_interval(j, "ego_speed", &r.ego_speed_lo, &r.ego_speed_hi); !s) return s;
    if (Status s = read_nonnegative(j, "agent_distance_max", false, &r.agent_distance_max); !s) {
      return s;
    }
    if (Status s = read_nonnegative(j, "agent_gap_min", false, &r.agent_gap_min); !s) return s;
    const auto count = j.find("agents_max");
    if (count == j.end()) return ranges_error("agents_max", "missing");
    if (!count->is_number_integer()) return ranges_error("agents_max", "not an integer");
    const std::int64_t n = count->get<std::int64_t>();
    if (n < 0 || n > 1000000) {
      return ranges_error("agents_max", std::to_string(n) + ": must be in [0, 1000000]");
    }
    r.agents_max = static_cast<int>(n);
    r.present = true;
    *out = r;
    return Status::ok();
  } catch (const std::exception& e) {
    return Status::format(StatusCode::kModelError, "model metadata 'training_ranges': %s",
                          e.what());
  }
}

std::vector<TensorSpec> expected_tensors(const ModelArch& a) {
  const std::int64_t d = a.d, v = a.vocab, eh = a.edge_hidden, f = a.ffn;
  std::vector<TensorSpec> t;
  t.push_back({"token_table.weight", {v, d}});
  t.push_back({"ego_table.weight", {2, d}});
  t.push_back({"type_table.weight", {kLaneTypes, d}});
  t.push_back({"motion_in.weight", {d, kMotionFeatures}});
  t.push_back({"motion_in.bias", {d}});
  t.push_back({"motion_out.weight", {d, d}});
  t.push_back({"motion_out.bias", {d}});
  t.push_back({"map_in.weight", {d, kMapFeatures}});
  t.push_back({"map_in.bias", {d}});
  t.push_back({"map_out.weight", {d, d}});
  t.push_back({"map_out.bias", {d}});
  t.push_back({"edge.weight", {eh, kEdgeFeatures}});
  t.push_back({"edge.bias", {eh}});
  for (int l = 0; l < a.layers; ++l) {
    const std::string p = "layers." + std::to_string(l);
    add_block(t, p + ".temporal", false, d, eh);
    add_block(t, p + ".map", true, d, eh);
    add_block(t, p + ".agent", false, d, eh);
    t.push_back({p + ".ffn_ln.weight", {d}});
    t.push_back({p + ".ffn_ln.bias", {d}});
    t.push_back({p + ".ffn_in.weight", {f, d}});
    t.push_back({p + ".ffn_in.bias", {f}});
    t.push_back({p + ".ffn_out.weight", {d, f}});
    t.push_back({p + ".ffn_out.bias", {d}});
  }
  t.push_back({"head_ln.weight", {d}});
  t.push_back({"head_ln.bias", {d}});
  t.push_back({"head.weight", {v, d}});
  t.push_back({"head.bias", {v}});
  t.push_back({"vocab.poses", {v, kStepsPerToken, 3}});
  return t;
}

Status Model::from_file(const SafetensorsFile& file, Model* out) {
  *out = Model{};
  try {
    ModelArch arch;
    if (Status s = read_format(file, &arch); !s) return s;
    const std::vector<TensorSpec> specs = expected_tensors(arch);
    std::vector<const TensorInfo*> found;
    std::size_t floats = 0;
    if (Status s = match_tensors(file, specs, &found, &floats); !s) return s;

    Model m;
    m.arch_ = arch;
    m.storage_.assign(floats, 0.0f);
    std::vector<const float*> views(specs.size());
    std::size_t pos = 0;
    for (std::size_t i = 0; i < specs.size(); ++i) {
      const TensorInfo* t = found[i];
      const std::size_t n = static_cast<std::size_t>(t->elements());
      float* dst = m.storage_.data() + pos;
      std::memcpy(dst, t->data, n * sizeof(float));  // little-endian host assumed (x86, arm64)
      for (std::size_t k = 0; k < n; ++k) {
        if (!std::isfinite(dst[k])) {
          return Status::format(StatusCode::kModelError,
                                "model tensor '%s': element %zu is not finite",
                                specs[i].name.c_str(), k);
        }
      }
      if (specs[i].name != "vocab.poses") m.parameters_ += static_cast<std::int64_t>(n);
      views[i] = dst;
      pos += (n + 15) / 16 * 16;
    }

    bind_weights(views, arch, m.weights_);

    if (const std::string* s = file.find_metadata("vocab_tolerance")) m.vocab_tolerance_ = *s;
    if (const std::string* s = file.find_metadata("training")) m.training_ = *s;
    // Older files have no ranges: then nothing is checked, which is no error.
    if (const std::string* s = file.find_metadata("training_ranges")) {
      if (Status st = parse_training_ranges(*s, &m.training_ranges_); !st) return st;
    }
    *out = std::move(m);
    return Status::ok();
  } catch (const std::exception& e) {
    *out = Model{};
    return Status::format(StatusCode::kModelError, "model file: %s", e.what());
  }
}

Status Model::from_bytes(const std::uint8_t* bytes, std::size_t size, Model* out) {
  SafetensorsFile file;
  if (Status s = parse_safetensors(bytes, size, &file); !s) {
    *out = Model{};
    return s;
  }
  return from_file(file, out);
}

Status Model::load(const std::string& path, Model* out) {
  std::vector<std::uint8_t> bytes;
  if (Status s = read_file_bytes(path, &bytes); !s) {
    *out = Model{};
    return s;
  }
  return from_bytes(bytes.data(), bytes.size(), out);
}

}  // namespace aimppi::engine
