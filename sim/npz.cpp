#include "aimppi/sim/npz.hpp"

#include <array>
#include <cstdio>
#include <cstring>

namespace aimppi::sim {

namespace {

void put16(std::vector<std::uint8_t>& b, std::uint32_t v) {
  b.push_back(static_cast<std::uint8_t>(v & 0xff));
  b.push_back(static_cast<std::uint8_t>((v >> 8) & 0xff));
}
void put32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  put16(b, v & 0xffff);
  put16(b, v >> 16);
}

const std::array<std::uint32_t, 256>& crc_table() {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t n) {
  const auto& t = crc_table();
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) c = t[(c ^ data[i]) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

void NpzWriter::add(const std::string& name, const char* descr,
                    const std::vector<std::size_t>& shape, const void* data, std::size_t bytes) {
  std::string dict = std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    dict += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) dict += ",";
    if (i + 1 < shape.size()) dict += " ";
  }
  dict += "), }";
  // Pad so that the data starts on a 64-byte boundary (magic 6 + version 2 + length 2).
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  Member m;
  m.name = name;
  m.payload = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0};
  put16(m.payload, static_cast<std::uint32_t>(dict.size()));
  m.payload.insert(m.payload.end(), dict.begin(), dict.end());
  const auto* p = static_cast<const std::uint8_t*>(data);
  m.payload.insert(m.payload.end(), p, p + bytes);
  members_.push_back(std::move(m));
}

// The project targets little-endian machines (x86-64, AArch64); raw copies
// are therefore the little-endian layout the descr strings promise.
void NpzWriter::add_f64(const std::string& name, const std::vector<std::size_t>& shape,
                        const std::vector<double>& v) {
  add(name, "<f8", shape, v.data(), v.size() * sizeof(double));
}
void NpzWriter::add_f32(const std::string& name, const std::vector<std::size_t>& shape,
                        const std::vector<float>& v) {
  add(name, "<f4", shape, v.data(), v.size() * sizeof(float));
}
void NpzWriter::add_i32(const std::string& name, const std::vector<std::size_t>& shape,
                        const std::vector<std::int32_t>& v) {
  add(name, "<i4", shape, v.data(), v.size() * sizeof(std::int32_t));
}
void NpzWriter::add_u8(const std::string& name, const std::vector<std::size_t>& shape,
                       const std::vector<std::uint8_t>& v) {
  add(name, "|u1", shape, v.data(), v.size());
}
void NpzWriter::add_text(const std::string& name, const std::string& text) {
  add(name, "|u1", {text.size()}, text.data(), text.size());
}

std::vector<std::uint8_t> NpzWriter::bytes() const {
  std::vector<std::uint8_t> out;
  std::vector<std::uint8_t> central;
  constexpr std::uint32_t kDosDate = (0u << 9) | (1u << 5) | 1u;  // 1980-01-01
  for (const auto& m : members_) {
    const std::string fname = m.name + ".npy";
    const std::uint32_t crc = crc32(m.payload.data(), m.payload.size());
    const auto size = static_cast<std::uint32_t>(m.payload.size());
    const auto offset = static_cast<std::uint32_t>(out.size());
    put32(out, 0x04034b50u);
    put16(out, 20);
    put16(out, 0);
    put16(out, 0);  // stored
    put16(out, 0);
    put16(out, kDosDate);
    put32(out, crc);
    put32(out, size);
    put32(out, size);
    put16(out, static_cast<std::uint32_t>(fname.size()));
    put16(out, 0);
    out.insert(out.end(), fname.begin(), fname.end());
    out.insert(out.end(), m.payload.begin(), m.payload.end());

    put32(central, 0x02014b50u);
    put16(central, 20);
    put16(central, 20);
    put16(central, 0);
    put16(central, 0);
    put16(central, 0);
    put16(central, kDosDate);
    put32(central, crc);
    put32(central, size);
    put32(central, size);
    put16(central, static_cast<std::uint32_t>(fname.size()));
    put16(central, 0);
    put16(central, 0);
    put16(central, 0);
    put16(central, 0);
    put32(central, 0);
    put32(central, offset);
    central.insert(central.end(), fname.begin(), fname.end());
  }
  const auto cd_offset = static_cast<std::uint32_t>(out.size());
  out.insert(out.end(), central.begin(), central.end());
  put32(out, 0x06054b50u);
  put16(out, 0);
  put16(out, 0);
  put16(out, static_cast<std::uint32_t>(members_.size()));
  put16(out, static_cast<std::uint32_t>(members_.size()));
  put32(out, static_cast<std::uint32_t>(central.size()));
  put32(out, cd_offset);
  put16(out, 0);
  return out;
}

Status NpzWriter::write(const std::string& path) const {
  const auto b = bytes();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    return Status::format(StatusCode::kIoError, "cannot open '%s' for writing", path.c_str());
  }
  const std::size_t n = std::fwrite(b.data(), 1, b.size(), f);
  const bool wrote = n == b.size();
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed)
    return Status::format(StatusCode::kIoError, "cannot write '%s'", path.c_str());
  return Status::ok();
}

}  // namespace aimppi::sim
