// A reader of NumPy .npz archives of the kind NpzWriter writes (and numpy's
// np.savez: stored, uncompressed members): every member's .npy header
// (format 1.0, 2.0 or 3.0) and raw little-endian data. Any byte string gives
// a Status naming what is wrong (sizes, offsets, CRC, header syntax), never
// a crash: the reader is fuzzed (fuzz/fuzz_npz.cpp).
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "aimppi/status.hpp"

namespace aimppi::sim {

struct NpyArray {
  std::string name;   // member name without ".npy"
  std::string descr;  // NumPy type string, e.g. "<f8", "|u1"
  bool fortran_order = false;
  std::vector<std::size_t> shape;  // () for a scalar
  std::vector<std::uint8_t> data;  // prod(shape) * item size bytes
};

// Parses an archive held in memory. Compressed members are refused
// (kInvalidInput: the project writes stored members only).
Status read_npz(const std::uint8_t* bytes, std::size_t size, std::vector<NpyArray>* out);
// Reads `path` (kIoError naming it when it cannot be read) and parses it.
Status read_npz_file(const std::string& path, std::vector<NpyArray>* out);

}  // namespace aimppi::sim
