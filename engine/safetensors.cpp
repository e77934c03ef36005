#include "engine/safetensors.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>

namespace aimppi::engine {
namespace {

using nlohmann::json;

DType parse_dtype(const std::string& s) {
  static constexpr std::pair<const char*, DType> kNames[] = {
      {"F32", DType::kF32}, {"F16", DType::kF16},  {"BF16", DType::kBF16}, {"F64", DType::kF64},
      {"I64", DType::kI64}, {"I32", DType::kI32},  {"I16", DType::kI16},   {"I8", DType::kI8},
      {"U8", DType::kU8},   {"BOOL", DType::kBool}};
  for (const auto& [name, t] : kNames) {
    if (s == name) return t;
  }
  return DType::kOther;
}

// Status messages hold at most Status::kMaxMessage characters: long names are
// shortened so that the constraint stays readable.
std::string short_name(std::string_view name) {
  constexpr std::size_t kMax = 80;
  if (name.size() <= kMax) return std::string(name);
  return std::string(name.substr(0, kMax)) + "...";
}

Status bad(const std::string& tensor, const char* what) {
  return Status::format(StatusCode::kModelError, "safetensors tensor '%s': %s",
                        short_name(tensor).c_str(), what);
}

// Reads a JSON value that must be a non-negative integer fitting in 63 bits.
bool as_u63(const json& v, std::uint64_t* out) {
  if (v.is_number_unsigned()) {
    *out = v.get<std::uint64_t>();
    return *out <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  }
  if (v.is_number_integer()) {
    const std::int64_t i = v.get<std::int64_t>();
    if (i < 0) return false;
    *out = static_cast<std::uint64_t>(i);
    return true;
  }
  return false;
}

Status parse_entry(const std::string& name, const json& v, SafetensorsFile* out) {
  if (!v.is_object()) return bad(name, "entry is not a JSON object");
  const auto dt = v.find("dtype");
  const auto sh = v.find("shape");
  const auto off = v.find("data_offsets");
  if (dt == v.end() || !dt->is_string()) return bad(name, "'dtype' missing or not a string");
  if (sh == v.end() || !sh->is_array()) return bad(name, "'shape' missing or not an array");
  if (off == v.end() || !off->is_array() || off->size() != 2) {
    return bad(name, "'data_offsets' missing or not [begin, end]");
  }
  TensorInfo t;
  t.name = name;
  t.dtype_name = dt->get<std::string>();
  t.dtype = parse_dtype(t.dtype_name);
  if (sh->size() > static_cast<std::size_t>(kMaxRank)) return bad(name, "rank above 8");
  std::uint64_t count = 1;
  for (const json& e : *sh) {
    std::uint64_t n = 0;
    if (!as_u63(e, &n)) return bad(name, "shape entry is not a non-negative integer");
    if (n != 0 && count > std::numeric_limits<std::uint64_t>::max() / n) {
      return bad(name, "element count overflows");
    }
    count *= n;
    t.shape.push_back(static_cast<std::int64_t>(n));
  }
  if (!as_u63((*off)[0], &t.begin) || !as_u63((*off)[1], &t.end)) {
    return bad(name, "data_offsets are not non-negative integers");
  }
  if (t.begin > t.end) return bad(name, "data_offsets begin > end");
  if (t.end > out->data_size) {
    return Status::format(StatusCode::kModelError,
                          "safetensors tensor '%s': data_offsets end %llu beyond the %llu-byte "
                          "data region (truncated file?)",
                          short_name(name).c_str(), static_cast<unsigned long long>(t.end),
                          static_cast<unsigned long long>(out->data_size));
  }
  const std::size_t es = dtype_size(t.dtype);
  if (es != 0) {
    if (count > std::numeric_limits<std::uint64_t>::max() / es) {
      return bad(name, "byte count overflows");
    }
    if (count * es != t.end - t.begin) {
      return Status::format(StatusCode::kModelError,
                            "safetensors tensor '%s': %llu bytes in data_offsets, shape and "
                            "dtype %s need %llu",
                            short_name(name).c_str(),
                            static_cast<unsigned long long>(t.end - t.begin), t.dtype_name.c_str(),
                            static_cast<unsigned long long>(count * es));
    }
  }
  t.data = out->data + t.begin;
  out->tensors.push_back(std::move(t));
  return Status::ok();
}

Status parse_header(const json& h, SafetensorsFile* out) {
  if (!h.is_object())
    return Status(StatusCode::kModelError, "safetensors header is not a JSON object");
  for (auto it = h.begin(); it != h.end(); ++it) {
    if (it.key() == "__metadata__") {
      if (!it->is_object()) {
        return Status(StatusCode::kModelError, "safetensors __metadata__ is not a JSON object");
      }
      for (auto m = it->begin(); m != it->end(); ++m) {
        if (!m->is_string()) {
          return Status::format(StatusCode::kModelError,
                                "safetensors __metadata__ '%s': value is not a string",
                                short_name(m.key()).c_str());
        }
        out->metadata.emplace_back(m.key(), m->get<std::string>());
      }
      continue;
    }
    if (Status s = parse_entry(it.key(), *it, out); !s) return s;
  }
  // The tensors must tile the data region: sorted by offset, each begins
  // where the previous ended and the last ends at the end of the file.
  std::vector<const TensorInfo*> order;
  order.reserve(out->tensors.size());
  for (const TensorInfo& t : out->tensors) order.push_back(&t);
  std::sort(order.begin(), order.end(), [](const TensorInfo* a, const TensorInfo* b) {
    return a->begin != b->begin ? a->begin < b->begin : a->end < b->end;
  });
  std::uint64_t pos = 0;
  for (const TensorInfo* t : order) {
    if (t->begin != pos) {
      return bad(t->name, t->begin < pos ? "data overlaps another tensor's"
                                         : "gap in the data region before this tensor");
    }
    pos = t->end;
  }
  if (pos != out->data_size) {
    return Status::format(
        StatusCode::kModelError, "safetensors data region is %llu bytes but the tensors cover %llu",
        static_cast<unsigned long long>(out->data_size), static_cast<unsigned long long>(pos));
  }
  return Status::ok();
}

}  // namespace

std::string_view to_string(DType t) {
  switch (t) {
    case DType::kF32:
      return "F32";
    case DType::kF16:
      return "F16";
    case DType::kBF16:
      return "BF16";
    case DType::kF64:
      return "F64";
    case DType::kI64:
      return "I64";
    case DType::kI32:
      return "I32";
    case DType::kI16:
      return "I16";
    case DType::kI8:
      return "I8";
    case DType::kU8:
      return "U8";
    case DType::kBool:
      return "BOOL";
    case DType::kOther:
      break;
  }
  return "other";
}

std::size_t dtype_size(DType t) {
  switch (t) {
    case DType::kF64:
    case DType::kI64:
      return 8;
    case DType::kF32:
    case DType::kI32:
      return 4;
    case DType::kF16:
    case DType::kBF16:
    case DType::kI16:
      return 2;
    case DType::kI8:
    case DType::kU8:
    case DType::kBool:
      return 1;
    case DType::kOther:
      break;
  }
  return 0;
}

std::int64_t TensorInfo::elements() const {
  std::int64_t n = 1;
  for (std::int64_t s : shape) n *= s;
  return n;
}

const TensorInfo* SafetensorsFile::find(std::string_view name) const {
  for (const TensorInfo& t : tensors) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

const std::string* SafetensorsFile::find_metadata(std::string_view key) const {
  for (const auto& [k, v] : metadata) {
    if (k == key) return &v;
  }
  return nullptr;
}

Status parse_safetensors(const std::uint8_t* bytes, std::size_t size, SafetensorsFile* out) {
  *out = SafetensorsFile{};
  if (size < 8) {
    return Status::format(StatusCode::kModelError,
                          "safetensors file is %zu bytes: shorter than its 8-byte header length",
                          size);
  }
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | bytes[i];
  if (n > kMaxHeaderBytes) {
    return Status::format(
        StatusCode::kModelError, "safetensors header length %llu exceeds the %llu-byte limit",
        static_cast<unsigned long long>(n), static_cast<unsigned long long>(kMaxHeaderBytes));
  }
  if (n > size - 8) {
    return Status::format(StatusCode::kModelError,
                          "safetensors header length %llu exceeds the %zu bytes after it "
                          "(truncated file?)",
                          static_cast<unsigned long long>(n), size - 8);
  }
  out->data = bytes + 8 + n;
  out->data_size = size - 8 - n;
  try {
    const char* begin = reinterpret_cast<const char*>(bytes + 8);
    json h = json::parse(begin, begin + n, nullptr, /*allow_exceptions=*/false);
    if (h.is_discarded()) {
      return Status(StatusCode::kModelError, "safetensors header is not valid JSON");
    }
    Status s = parse_header(h, out);
    if (!s) {
      const SafetensorsFile empty;
      out->tensors = empty.tensors;
      out->metadata = empty.metadata;
    }
    return s;
  } catch (const std::exception& e) {
    // nlohmann may still throw on allocation failure or invalid UTF-8 when a
    // string is copied out; report it rather than let it escape.
    return Status::format(StatusCode::kModelError, "safetensors header: %s", e.what());
  }
}

Status read_file_bytes(const std::string& path, std::vector<std::uint8_t>* bytes) {
  bytes->clear();
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    return Status::format(StatusCode::kIoError, "cannot open model file '%s'",
                          short_name(path).c_str());
  }
  Status s;
  try {
    std::uint8_t buf[1 << 16];
    std::size_t got = 0;
    while ((got = std::fread(buf, 1, sizeof(buf), f)) > 0)
      bytes->insert(bytes->end(), buf, buf + got);
    if (std::ferror(f)) {
      s = Status::format(StatusCode::kIoError, "error reading model file '%s'",
                         short_name(path).c_str());
    }
  } catch (const std::exception&) {
    s = Status::format(StatusCode::kIoError, "out of memory reading model file '%s'",
                       short_name(path).c_str());
  }
  std::fclose(f);
  return s;
}

}  // namespace aimppi::engine
