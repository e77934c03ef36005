#include "aimppi/sim/npz_reader.hpp"

#include <cstdio>
#include <cstring>
#include <limits>
#include <string_view>

#include "aimppi/sim/npz.hpp"

namespace aimppi::sim {

namespace {

constexpr std::uint32_t kLocalHeader = 0x04034b50u, kCentralHeader = 0x02014b50u,
                        kEndOfDirectory = 0x06054b50u;

Status bad(const char* what) {
  return Status::format(StatusCode::kInvalidInput, "npz: %s", what);
}

// Bounds-checked little-endian reads.
struct Bytes {
  const std::uint8_t* p;
  std::size_t n;
  bool has(std::size_t at, std::size_t len) const { return at <= n && len <= n - at; }
  std::uint32_t u16(std::size_t at) const { return p[at] | (p[at + 1] << 8); }
  std::uint32_t u32(std::size_t at) const {
    return u16(at) | (static_cast<std::uint32_t>(u16(at + 2)) << 16);
  }
};

// Item size of a descr of the form <f8, |u1, =i4 ("" or an unknown kind: 0).
std::size_t item_size(std::string_view descr) {
  if (descr.size() != 3 || (descr[0] != '<' && descr[0] != '|' && descr[0] != '=')) return 0;
  const char kind = descr[1], bytes = descr[2];
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b') return 0;
  return (bytes == '1' || bytes == '2' || bytes == '4' || bytes == '8')
             ? static_cast<std::size_t>(bytes - '0')
             : 0;
}

// The .npy header dictionary: {'descr': '<f8', 'fortran_order': False,
// 'shape': (2, 3), } in any key order, with optional spaces.
class DictParser {
 public:
  explicit DictParser(std::string_view s) : s_(s) {}
  Status parse(NpyArray* a) {
    bool descr = false, order = false, shape = false;
    if (!eat('{')) return bad(".npy header: expected '{'");
    while (!peek('}')) {
      std::string key;
      if (!quoted(&key) || !eat(':')) return bad(".npy header: expected 'key':");
      if (key == "descr" && !descr) {
        if (!quoted(&a->descr)) return bad(".npy header: descr must be a string");
        descr = true;
      } else if (key == "fortran_order" && !order) {
        if (word("True")) {
          a->fortran_order = true;
        } else if (word("False")) {
          a->fortran_order = false;
        } else {
          return bad(".npy header: fortran_order must be True or False");
        }
        order = true;
      } else if (key == "shape" && !shape) {
        if (Status st = tuple(&a->shape); !st) return st;
        shape = true;
      } else {
        return bad(".npy header: unknown or repeated key");
      }
      if (!eat(',') && !peek('}')) return bad(".npy header: expected ',' or '}'");
    }
    eat('}');
    if (!descr || !order || !shape)
      return bad(".npy header: descr, fortran_order or shape missing");
    skip();
    return i_ == s_.size() ? Status::ok() : bad(".npy header: text after '}'");
  }

 private:
  void skip() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n')) ++i_;
  }
  bool peek(char c) {
    skip();
    return i_ < s_.size() && s_[i_] == c;
  }
  bool eat(char c) {
    if (!peek(c)) return false;
    ++i_;
    return true;
  }
  bool word(std::string_view w) {
    skip();
    if (s_.substr(i_, w.size()) != w) return false;
    i_ += w.size();
    return true;
  }
  bool quoted(std::string* out) {
    if (!eat('\'')) return false;
    const std::size_t end = s_.find('\'', i_);
    if (end == std::string_view::npos) return false;
    out->assign(s_.substr(i_, end - i_));
    i_ = end + 1;
    return true;
  }
  Status tuple(std::vector<std::size_t>* shape) {
    shape->clear();
    if (!eat('(')) return bad(".npy header: shape must be a tuple");
    while (!eat(')')) {
      skip();
      std::size_t v = 0;
      const std::size_t start = i_;
      while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') {
        if (v > (std::numeric_limits<std::size_t>::max() - 9) / 10) {
          return bad(".npy header: shape entry too large");
        }
        v = v * 10 + static_cast<std::size_t>(s_[i_++] - '0');
      }
      if (i_ == start) return bad(".npy header: shape entries must be integers");
      shape->push_back(v);
      if (shape->size() > 32) return bad(".npy header: more than 32 dimensions");
      if (!eat(',') && !peek(')')) return bad(".npy header: expected ',' or ')' in shape");
    }
    return Status::ok();
  }

  std::string_view s_;
  std::size_t i_ = 0;
};

Status parse_npy(const std::uint8_t* p, std::size_t n, NpyArray* a) {
  static const std::uint8_t kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  if (n < 10 || std::memcmp(p, kMagic, 6) != 0) return bad(".npy member: bad magic");
  const int major = p[6];
  std::size_t header = 0, start = 0;
  if (major == 1) {
    header = p[8] | (p[9] << 8);
    start = 10;
  } else if (major == 2 || major == 3) {
    if (n < 12) return bad(".npy member: truncated header length");
    header = Bytes{p, n}.u32(8);
    start = 12;
  } else {
    return bad(".npy member: unknown format version");
  }
  if (header > n - start) return bad(".npy member: header longer than the member");
  if (Status s = DictParser({reinterpret_cast<const char*>(p + start), header}).parse(a); !s) {
    return s;
  }
  const std::size_t item = item_size(a->descr);
  if (item == 0) return bad(".npy member: unsupported descr");
  std::size_t count = 1;
  for (std::size_t d : a->shape) {
    if (d != 0 && count > std::numeric_limits<std::size_t>::max() / d) {
      return bad(".npy member: shape overflows");
    }
    count *= d;
  }
  const std::size_t body = n - start - header;
  if (count > body / item || count * item != body) {
    return bad(".npy member: data size does not match the shape");
  }
  a->data.assign(p + start + header, p + n);
  return Status::ok();
}

// The end-of-central-directory record: the last one within the final
// 64 KiB + 22 bytes (a zip comment may follow it).
bool find_end(const Bytes& b, std::size_t* at) {
  if (b.n < 22) return false;
  const std::size_t lowest = b.n > 22 + 65535 ? b.n - 22 - 65535 : 0;
  for (std::size_t i = b.n - 22 + 1; i-- > lowest;) {
    if (b.u32(i) == kEndOfDirectory) {
      *at = i;
      return true;
    }
  }
  return false;
}

Status read_member(const Bytes& b, std::size_t central, std::size_t* next, NpyArray* a) {
  if (!b.has(central, 46) || b.u32(central) != kCentralHeader) {
    return bad("central directory entry out of range or bad signature");
  }
  const std::uint32_t method = b.u16(central + 10), crc = b.u32(central + 16);
  const std::size_t packed = b.u32(central + 20), size = b.u32(central + 24);
  const std::size_t name_len = b.u16(central + 28), extra = b.u16(central + 30),
                    comment = b.u16(central + 32), local = b.u32(central + 42);
  if (!b.has(central + 46, name_len + extra + comment))
    return bad("central entry name out of range");
  *next = central + 46 + name_len + extra + comment;
  std::string name(reinterpret_cast<const char*>(b.p + central + 46), name_len);
  if (method != 0) return bad("compressed member (only stored members are read)");
  if (packed != size) return bad("stored member with different packed and unpacked sizes");
  if (name.size() < 5 || name.compare(name.size() - 4, 4, ".npy") != 0) {
    return bad("member name does not end in .npy");
  }
  if (!b.has(local, 30) || b.u32(local) != kLocalHeader) return bad("local header out of range");
  const std::size_t data = local + 30 + b.u16(local + 26) + b.u16(local + 28);
  if (!b.has(data, size)) return bad("member data out of range");
  if (crc32(b.p + data, size) != crc) return bad("member CRC-32 mismatch");
  a->name = name.substr(0, name.size() - 4);
  return parse_npy(b.p + data, size, a);
}

}  // namespace

Status read_npz(const std::uint8_t* bytes, std::size_t size, std::vector<NpyArray>* out) {
  out->clear();
  const Bytes b{bytes, size};
  std::size_t end = 0;
  if (bytes == nullptr || !find_end(b, &end)) return bad("no end-of-central-directory record");
  const std::size_t entries = b.u16(end + 10), dir_size = b.u32(end + 12),
                    dir_offset = b.u32(end + 16);
  if (!b.has(dir_offset, dir_size) || dir_offset + dir_size > end) {
    return bad("central directory out of range");
  }
  std::size_t at = dir_offset;
  for (std::size_t i = 0; i < entries; ++i) {
    NpyArray a;
    std::size_t next = 0;
    if (Status s = read_member(b, at, &next, &a); !s) {
      out->clear();
      return Status::format(StatusCode::kInvalidInput, "%s (member %zu)",
                            std::string(s.message()).c_str(), i);
    }
    if (next > dir_offset + dir_size) {
      out->clear();
      return bad("central directory entry past the directory's end");
    }
    at = next;
    out->push_back(std::move(a));
  }
  return Status::ok();
}

Status read_npz_file(const std::string& path, std::vector<NpyArray>* out) {
  out->clear();
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return Status::format(StatusCode::kIoError, "cannot open '%s'", path.c_str());
  std::vector<std::uint8_t> bytes;
  std::uint8_t buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof(buf), f)) > 0;) {
    bytes.insert(bytes.end(), buf, buf + n);
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) return Status::format(StatusCode::kIoError, "cannot read '%s'", path.c_str());
  const Status s = read_npz(bytes.data(), bytes.size(), out);
  if (!s) {
    return Status::format(StatusCode::kInvalidInput, "%s: %s", path.c_str(),
                          std::string(s.message()).c_str());
  }
  return s;
}

}  // namespace aimppi::sim
