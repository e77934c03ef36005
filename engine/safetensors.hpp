// A bounds-checked reader of the safetensors container format.
//
// Layout of a file: an 8-byte little-endian header length N, N bytes of UTF-8
// JSON, then the data region. The JSON object maps each tensor name to
// {"dtype": "F32", "shape": [...], "data_offsets": [begin, end]} (byte offsets
// relative to the data region) and may hold "__metadata__", an object of
// string values.
//
// The parser never trusts the file: the header length is limited, every
// offset, shape and byte count is checked (including overflow), tensors must
// tile the data region without gaps or overlaps, and every failure is a
// Status of code kModelError naming the tensor or field. It never throws,
// aborts or prints.
//
// Thread-safety: a parsed SafetensorsFile is immutable; concurrent readers are
// fine. It does not own the bytes it views: keep them alive.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "aimppi/status.hpp"

namespace aimppi::engine {

// Header length accepted (the reference implementation's limit).
inline constexpr std::uint64_t kMaxHeaderBytes = 100u * 1024u * 1024u;
// Tensor rank accepted.
inline constexpr int kMaxRank = 8;

enum class DType : std::uint8_t {
  kF32,
  kF16,
  kBF16,
  kF64,
  kI64,
  kI32,
  kI16,
  kI8,
  kU8,
  kBool,
  kOther
};

std::string_view to_string(DType t);
// Bytes per element, 0 for kOther.
std::size_t dtype_size(DType t);

struct TensorInfo {
  std::string name;
  DType dtype = DType::kOther;
  std::string dtype_name;              // as written in the file
  std::vector<std::int64_t> shape;     // each >= 0
  std::uint64_t begin = 0, end = 0;    // byte offsets in the data region
  const std::uint8_t* data = nullptr;  // begin of the tensor's bytes (unaligned)
  std::int64_t elements() const;
};

struct SafetensorsFile {
  std::vector<TensorInfo> tensors;                            // in file order
  std::vector<std::pair<std::string, std::string>> metadata;  // "__metadata__"
  const std::uint8_t* data = nullptr;                         // data region
  std::size_t data_size = 0;

  const TensorInfo* find(std::string_view name) const;
  const std::string* find_metadata(std::string_view key) const;
};

// Parses `size` bytes at `bytes` into *out (which views, not copies, them).
Status parse_safetensors(const std::uint8_t* bytes, std::size_t size, SafetensorsFile* out);

// Reads a whole file into *bytes. kIoError names the path when it cannot.
Status read_file_bytes(const std::string& path, std::vector<std::uint8_t>* bytes);

}  // namespace aimppi::engine
