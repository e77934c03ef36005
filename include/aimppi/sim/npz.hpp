// A minimal writer of NumPy .npz archives: an uncompressed zip whose members
// are .npy (format 1.0) arrays, readable with numpy.load. Byte-for-byte
// deterministic (fixed timestamps), so the same data gives the same file.
// Thread-safety: one writer per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "aimppi/status.hpp"

namespace aimppi::sim {

class NpzWriter {
 public:
  // `descr` is the NumPy type string ("<f8", "<f4", "<i4", "|u1"); `data`
  // holds prod(shape) elements of that type, little-endian, row-major.
  void add(const std::string& name, const char* descr, const std::vector<std::size_t>& shape,
           const void* data, std::size_t bytes);
  void add_f64(const std::string& name, const std::vector<std::size_t>& shape,
               const std::vector<double>& v);
  void add_f32(const std::string& name, const std::vector<std::size_t>& shape,
               const std::vector<float>& v);
  void add_i32(const std::string& name, const std::vector<std::size_t>& shape,
               const std::vector<std::int32_t>& v);
  void add_u8(const std::string& name, const std::vector<std::size_t>& shape,
              const std::vector<std::uint8_t>& v);
  // A text (e.g. JSON) as a 1-D uint8 array: bytes(a).decode() in Python.
  void add_text(const std::string& name, const std::string& text);

  // The archive's bytes, and writing them to a file (kIoError naming the path).
  std::vector<std::uint8_t> bytes() const;
  Status write(const std::string& path) const;

 private:
  struct Member {
    std::string name;  // without ".npy"
    std::vector<std::uint8_t> payload;
  };
  std::vector<Member> members_;
};

std::uint32_t crc32(const std::uint8_t* data, std::size_t n);

}  // namespace aimppi::sim
