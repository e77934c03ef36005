// Test helper: writes safetensors files, including small randomly
// initialised predictor models, so that engine tests need no trained model.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "engine/model_weights.hpp"

namespace aimppi::engine::test {

struct NamedTensor {
  std::string name;
  std::string dtype = "F32";
  std::vector<std::int64_t> shape;
  std::vector<std::uint8_t> bytes;
};

using Metadata = std::vector<std::pair<std::string, std::string>>;

// The container: 8-byte length, JSON header padded with spaces to a multiple
// of 8 (as the reference writer does), tensors back to back in list order.
inline std::vector<std::uint8_t> write_safetensors(const std::vector<NamedTensor>& tensors,
                                                   const Metadata& metadata) {
  nlohmann::ordered_json h = nlohmann::ordered_json::object();
  if (!metadata.empty()) {
    nlohmann::ordered_json m = nlohmann::ordered_json::object();
    for (const auto& [k, v] : metadata) m[k] = v;
    h["__metadata__"] = m;
  }
  std::uint64_t off = 0;
  for (const NamedTensor& t : tensors) {
    h[t.name] = {
        {"dtype", t.dtype}, {"shape", t.shape}, {"data_offsets", {off, off + t.bytes.size()}}};
    off += t.bytes.size();
  }
  std::string text = h.dump();
  while (text.size() % 8 != 0) text += ' ';
  std::vector<std::uint8_t> out(8 + text.size() + off);
  const std::uint64_t n = text.size();
  for (int i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(n >> (8 * i));
  std::memcpy(out.data() + 8, text.data(), text.size());
  std::size_t pos = 8 + text.size();
  for (const NamedTensor& t : tensors) {
    if (!t.bytes.empty()) std::memcpy(out.data() + pos, t.bytes.data(), t.bytes.size());
    pos += t.bytes.size();
  }
  return out;
}

inline NamedTensor float_tensor(std::string name, std::vector<std::int64_t> shape,
                                const std::vector<float>& values) {
  NamedTensor t;
  t.name = std::move(name);
  t.shape = std::move(shape);
  t.bytes.resize(values.size() * sizeof(float));
  if (!values.empty()) std::memcpy(t.bytes.data(), values.data(), t.bytes.size());
  return t;
}

inline std::string arch_json(const ModelArch& a) {
  nlohmann::json j = {{"d", a.d},
                      {"heads", a.heads},
                      {"layers", a.layers},
                      {"ffn", a.ffn},
                      {"edge_hidden", a.edge_hidden},
                      {"vocab", a.vocab},
                      {"map_neighbours", a.map_neighbours},
                      {"agent_neighbours", a.agent_neighbours},
                      {"window", a.window},
                      {"map_radius", a.map_radius},
                      {"agent_radius", a.agent_radius},
                      {"token_box", {a.token_box_length, a.token_box_width}}};
  return j.dump();
}

inline Metadata default_metadata(const ModelArch& a) {
  return {{"format", kModelFormat},
          {"format_version", kModelFormatVersion},
          {"arch", arch_json(a)},
          {"vocab_tolerance", "0.1"},
          {"training", "{}"}};
}

// Plausible motion tokens: token 0 stands still, the others drive at speeds
// up to 15 m/s on arcs of curvature up to +-0.08 1/m.
inline std::vector<float> test_vocab(int vocab, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> speed(0.0f, 15.0f), curv(-0.08f, 0.08f);
  std::vector<float> p(static_cast<std::size_t>(vocab) * 15, 0.0f);
  for (int k = 1; k < vocab; ++k) {
    const float v = speed(rng), c = curv(rng);
    for (int j = 0; j < 5; ++j) {
      const float s = v * 0.1f * (j + 1), th = c * s;
      float* q = &p[(k * 5 + j) * 3];
      q[0] = std::abs(c) > 1e-4f ? std::sin(th) / c : s;
      q[1] = std::abs(c) > 1e-4f ? (1.0f - std::cos(th)) / c : 0.0f;
      q[2] = th;
    }
  }
  return p;
}

// Every expected tensor with random values (Linear weights ~ U(+-1/sqrt(in)),
// LayerNorm scales near 1) and the test vocabulary.
inline std::vector<NamedTensor> random_tensors(const ModelArch& a, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<NamedTensor> out;
  for (const TensorSpec& s : expected_tensors(a)) {
    std::size_t n = 1;
    for (std::int64_t e : s.shape) n *= static_cast<std::size_t>(e);
    std::vector<float> v(n);
    if (s.name == "vocab.poses") {
      v = test_vocab(a.vocab, seed + 1);
    } else {
      const bool ln = s.name.find("ln") != std::string::npos;
      const bool weight = s.name.size() > 7 && s.name.substr(s.name.size() - 7) == ".weight";
      float scale = 0.5f;
      if (ln) {
        scale = 0.1f;
      } else if (weight && s.shape.size() == 2) {
        scale = 1.0f / std::sqrt(static_cast<float>(s.shape[1]));
      }
      std::uniform_real_distribution<float> u(-scale, scale);
      for (float& x : v) x = u(rng) + (ln && weight ? 1.0f : 0.0f);
    }
    out.push_back(float_tensor(s.name, s.shape, v));
  }
  return out;
}

inline ModelArch small_arch(int vocab = 40) {
  ModelArch a;
  a.d = 16;
  a.heads = 2;
  a.layers = 2;
  a.ffn = 24;
  a.edge_hidden = 8;
  a.vocab = vocab;
  a.map_neighbours = 4;
  a.agent_neighbours = 3;
  a.window = 3;
  return a;
}

inline std::vector<std::uint8_t> random_model_bytes(const ModelArch& a, std::uint32_t seed) {
  return write_safetensors(random_tensors(a, seed), default_metadata(a));
}

}  // namespace aimppi::engine::test
