// The safetensors parser and the model loader refuse every malformed or
// mismatched file with a kModelError status naming the problem.
#include <gtest/gtest.h>

#include <string>

#include "engine/model_weights.hpp"
#include "support/model_writer.hpp"

namespace aimppi::engine {
namespace {

using test::NamedTensor;

std::string load_error(const std::vector<std::uint8_t>& bytes) {
  Model m;
  const Status s = Model::from_bytes(bytes.data(), bytes.size(), &m);
  EXPECT_FALSE(s.is_ok());
  EXPECT_FALSE(m.loaded());
  if (!s.is_ok()) {
    EXPECT_EQ(s.code(), StatusCode::kModelError) << s.message();
  }
  return std::string(s.message());
}

std::vector<std::uint8_t> with_tensors(const std::vector<NamedTensor>& t) {
  return test::write_safetensors(t, test::default_metadata(test::small_arch()));
}

std::vector<NamedTensor> good_tensors() {
  return test::random_tensors(test::small_arch(), 7);
}

// Header bytes of a file whose header is `json` (data region `data`).
std::vector<std::uint8_t> raw(const std::string& json, std::size_t data = 0) {
  std::vector<std::uint8_t> out(8 + json.size() + data, 0);
  const std::uint64_t n = json.size();
  for (int i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(n >> (8 * i));
  std::memcpy(out.data() + 8, json.data(), json.size());
  return out;
}

TEST(Loader, LoadsAValidModel) {
  const auto bytes = test::random_model_bytes(test::small_arch(), 1);
  Model m;
  const Status s = Model::from_bytes(bytes.data(), bytes.size(), &m);
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_TRUE(m.loaded());
  EXPECT_EQ(m.arch().vocab, 40);
  EXPECT_EQ(m.weights().layers.size(), 2u);
  EXPECT_EQ(m.vocab_tolerance(), "0.1");
  EXPECT_GT(m.parameter_count(), 1000);
  // Views are 64-byte aligned.
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(m.weights().head_w) % 64, 0u);
}

TEST(Loader, TruncatedFile) {
  auto bytes = test::random_model_bytes(test::small_arch(), 1);
  EXPECT_NE(load_error({bytes.begin(), bytes.begin() + 5}).find("shorter than its 8-byte"),
            std::string::npos);
  EXPECT_NE(load_error({bytes.begin(), bytes.begin() + 100}).find("truncated"), std::string::npos);
  bytes.resize(bytes.size() - 4);  // the last tensor loses its end
  const std::string e = load_error(bytes);
  EXPECT_NE(e.find("vocab.poses"), std::string::npos) << e;
  EXPECT_NE(e.find("beyond"), std::string::npos) << e;
}

TEST(Loader, WrongDtype) {
  auto t = good_tensors();
  for (auto& x : t) {
    if (x.name == "head.bias") x.dtype = "F16", x.bytes.resize(x.bytes.size() / 2);
  }
  const std::string e = load_error(with_tensors(t));
  EXPECT_NE(e.find("head.bias"), std::string::npos) << e;
  EXPECT_NE(e.find("F16"), std::string::npos) << e;
}

TEST(Loader, WrongShape) {
  auto t = good_tensors();
  for (auto& x : t) {
    if (x.name == "layers.1.map.wk.weight") x.shape = {8, 32};  // same byte count
  }
  const std::string e = load_error(with_tensors(t));
  EXPECT_NE(e.find("layers.1.map.wk.weight"), std::string::npos) << e;
  EXPECT_NE(e.find("[8,32]"), std::string::npos) << e;
  EXPECT_NE(e.find("[16,16]"), std::string::npos) << e;
}

TEST(Loader, ShapeAndBytesDisagree) {
  auto t = good_tensors();
  t[0].shape[0] += 1;
  const std::string e = load_error(with_tensors(t));
  EXPECT_NE(e.find(t[0].name), std::string::npos) << e;
  EXPECT_NE(e.find("need"), std::string::npos) << e;
}

TEST(Loader, MissingTensor) {
  auto t = good_tensors();
  std::erase_if(t, [](const NamedTensor& x) { return x.name == "layers.0.agent.wve.weight"; });
  const std::string e = load_error(with_tensors(t));
  EXPECT_NE(e.find("layers.0.agent.wve.weight"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
}

TEST(Loader, ExtraTensor) {
  auto t = good_tensors();
  t.push_back(test::float_tensor("layers.0.temporal.ln_src.weight", {16}, std::vector<float>(16)));
  const std::string e = load_error(with_tensors(t));
  EXPECT_NE(e.find("layers.0.temporal.ln_src.weight"), std::string::npos) << e;
  EXPECT_NE(e.find("not part"), std::string::npos) << e;
}

TEST(Loader, NonFiniteWeight) {
  auto t = good_tensors();
  const float nan = std::nanf("");
  std::memcpy(t[3].bytes.data() + 4, &nan, 4);
  const std::string e = load_error(with_tensors(t));
  EXPECT_NE(e.find(t[3].name), std::string::npos) << e;
  EXPECT_NE(e.find("not finite"), std::string::npos) << e;
}

TEST(Loader, BadJson) {
  EXPECT_NE(load_error(raw("{\"a\": [1, 2")).find("not valid JSON"), std::string::npos);
  EXPECT_NE(load_error(raw("[1, 2, 3]")).find("not a JSON object"), std::string::npos);
  EXPECT_NE(load_error(raw("{\"t\": 3}")).find("'t'"), std::string::npos);
  EXPECT_NE(load_error(raw("{\"t\": {\"dtype\": \"F32\", \"shape\": [2]}}")).find("data_offsets"),
            std::string::npos);
  EXPECT_NE(
      load_error(raw("{\"t\": {\"dtype\": \"F32\", \"shape\": [-2], \"data_offsets\": [0, 8]}}", 8))
          .find("non-negative"),
      std::string::npos);
  EXPECT_NE(load_error(raw("{\"__metadata__\": {\"format\": 3}}")).find("format"),
            std::string::npos);
}

TEST(Loader, OffsetsOutOfRange) {
  // end beyond the data region, begin > end, overlap, gap, uncovered tail.
  const char* kF = R"({"t": {"dtype": "F32", "shape": [2], "data_offsets": [%s]}%s})";
  auto make = [&](const char* offs, const char* more, std::size_t data) {
    char buf[512];
    std::snprintf(buf, sizeof(buf), kF, offs, more);
    return raw(buf, data);
  };
  EXPECT_NE(load_error(make("0, 8", "", 4)).find("beyond"), std::string::npos);
  EXPECT_NE(load_error(make("8, 0", "", 8)).find("begin > end"), std::string::npos);
  EXPECT_NE(
      load_error(
          make("0, 8", R"(, "u": {"dtype": "F32", "shape": [2], "data_offsets": [4, 12]})", 12))
          .find("overlaps"),
      std::string::npos);
  EXPECT_NE(load_error(make("4, 12", "", 12)).find("gap"), std::string::npos);
  EXPECT_NE(load_error(make("0, 8", "", 16)).find("cover"), std::string::npos);
  EXPECT_NE(load_error(make("0, 18446744073709551615", "", 8)).find("'t'"), std::string::npos);
}

TEST(Loader, HeaderLengthLimit) {
  std::vector<std::uint8_t> b(16, 0);
  b[7] = 0x10;  // 2^60 bytes
  EXPECT_NE(load_error(b).find("limit"), std::string::npos);
}

TEST(Loader, MetadataChecks) {
  const auto t = good_tensors();
  const auto arch = test::small_arch();
  auto md = test::default_metadata(arch);
  auto with = [&](const std::string& key, const std::string& value) {
    auto m = md;
    for (auto& kv : m) {
      if (kv.first == key) kv.second = value;
    }
    return test::write_safetensors(t, m);
  };
  EXPECT_NE(load_error(with("format", "other")).find("'format'"), std::string::npos);
  EXPECT_NE(load_error(with("format_version", "2")).find("format_version"), std::string::npos);
  EXPECT_NE(load_error(with("arch", "{")).find("'arch'"), std::string::npos);
  auto a2 = arch;
  a2.heads = 3;  // does not divide d = 16
  EXPECT_NE(load_error(with("arch", test::arch_json(a2))).find("heads"), std::string::npos);
  std::string no_window = test::arch_json(arch);
  no_window.replace(no_window.find("\"window\""), 8, "\"windoh\"");
  EXPECT_NE(load_error(with("arch", no_window)).find("'window': missing"), std::string::npos);
  EXPECT_NE(load_error(test::write_safetensors(t, {})).find("'format' missing"), std::string::npos);
  // An architecture that disagrees with the tensors: the tensor is named.
  auto a3 = arch;
  a3.ffn = 32;
  EXPECT_NE(load_error(with("arch", test::arch_json(a3))).find("layers.0.ffn_in.weight"),
            std::string::npos);
}

// The optional "training_ranges" metadata: parsed when present, absent in
// older files (no error, present = false), refused naming the key and the
// field when malformed.
TEST(Loader, TrainingRanges) {
  const auto t = good_tensors();
  const std::string good =
      R"({"version": 1, "agent_radius": 60.0, "agent_speed": [0.0, 17.5], "ego_speed": [0.5, 16],)"
      R"( "agent_distance_max": 59.9, "agent_gap_min": 6.25, "agents_max": 7, "episodes": 3})";
  auto with_ranges = [&](const std::string& value) {
    auto md = test::default_metadata(test::small_arch());
    md.emplace_back("training_ranges", value);
    return test::write_safetensors(t, md);
  };
  {
    const auto bytes = with_ranges(good);
    Model m;
    const Status s = Model::from_bytes(bytes.data(), bytes.size(), &m);
    ASSERT_TRUE(s.is_ok()) << s.message();
    const TrainingRanges& r = m.training_ranges();
    EXPECT_TRUE(r.present);
    EXPECT_EQ(r.version, 1);
    EXPECT_DOUBLE_EQ(r.agent_radius, 60.0);
    EXPECT_DOUBLE_EQ(r.agent_speed_lo, 0.0);
    EXPECT_DOUBLE_EQ(r.agent_speed_hi, 17.5);
    EXPECT_DOUBLE_EQ(r.ego_speed_lo, 0.5);
    EXPECT_DOUBLE_EQ(r.ego_speed_hi, 16.0);
    EXPECT_DOUBLE_EQ(r.agent_distance_max, 59.9);
    EXPECT_DOUBLE_EQ(r.agent_gap_min, 6.25);
    EXPECT_EQ(r.agents_max, 7);
  }
  {
    const auto bytes = test::random_model_bytes(test::small_arch(), 1);  // no ranges
    Model m;
    ASSERT_TRUE(Model::from_bytes(bytes.data(), bytes.size(), &m).is_ok());
    EXPECT_FALSE(m.training_ranges().present);
  }
  // Malformed: (value, field the message must name).
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string v = good;
    const auto at = v.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return v.replace(at, from.size(), to);
  };
  const std::pair<std::string, std::string> bad[] = {
      {"{\"version\": 1,", "not valid JSON"},
      {"[1, 2]", "not a JSON object"},
      {edit("\"version\": 1", "\"version\": 2"), "'version'"},
      {edit("\"version\": 1,", ""), "'version': missing"},
      {edit("\"agent_radius\": 60.0", "\"agent_radius\": 0"), "'agent_radius'"},
      {edit("[0.0, 17.5]", "[18.0, 17.5]"), "'agent_speed': lo = 18 > hi = 17.5"},
      {edit("[0.0, 17.5]", "[-1.0, 17.5]"), "'agent_speed'"},
      {edit("[0.0, 17.5]", "[0.0]"), "'agent_speed': not [lo, hi]"},
      // Non-finite values are not JSON (Python writes NaN, Infinity).
      {edit("[0.5, 16]", "[0.5, 1e999]"), "not valid JSON"},
      {edit("[0.5, 16]", "[0.5, NaN]"), "not valid JSON"},
      {edit("[0.5, 16]", "[0.5, Infinity]"), "not valid JSON"},
      {edit("\"ego_speed\"", "\"eggo_speed\""), "'ego_speed': missing"},
      {edit("59.9", "-3"), "'agent_distance_max'"},
      {edit("59.9", "\"far\""), "'agent_distance_max': not a number"},
      {edit("6.25", "-0.5"), "'agent_gap_min'"},
      {edit("\"agents_max\": 7", "\"agents_max\": 7.5"), "'agents_max': not an integer"},
      {edit("\"agents_max\": 7", "\"agents_max\": -1"), "'agents_max'"},
  };
  for (const auto& [value, field] : bad) {
    const std::string e = load_error(with_ranges(value));
    EXPECT_NE(e.find("training_ranges"), std::string::npos) << value << ": " << e;
    EXPECT_NE(e.find(field), std::string::npos) << value << ": " << e;
  }
}

TEST(Loader, MissingFile) {
  Model m;
  const Status s = Model::load("/nonexistent/garpm.safetensors", &m);
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(s.message().find("/nonexistent/garpm.safetensors"), std::string_view::npos);
}

}  // namespace
}  // namespace aimppi::engine
