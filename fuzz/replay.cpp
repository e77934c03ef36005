// Deterministic fuzz driver for the model loader, built with any compiler so
// that CTest runs it in every build (and under ASan/UBSan in CI): replays the
// files given on the command line, then feeds seeded mutations of valid model
// files (bit flips, byte edits, truncations, number edits inside the JSON
// header, header-length edits, splices) to LLVMFuzzerTestOneInput.
//
//   fuzz_loader_replay [--iterations N] [--seed S] [--write-seeds DIR] [FILE...]
//
// --write-seeds writes the seed inputs as a corpus for the libFuzzer target.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "engine/safetensors.hpp"
#include "support/model_writer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::vector<std::uint8_t>;

std::vector<Bytes> seeds() {
  using namespace aimppi::engine;
  std::vector<Bytes> s;
  ModelArch a = test::small_arch(12);
  a.layers = 1;
  a.d = 8;
  a.ffn = 8;
  a.edge_hidden = 4;
  s.push_back(test::random_model_bytes(a, 1));
  a.heads = 1;
  a.layers = 2;
  s.push_back(test::random_model_bytes(a, 2));
  // A bare container with a few dtypes and metadata.
  std::vector<test::NamedTensor> t = {test::float_tensor("a", {2, 2}, {1, 2, 3, 4}),
                                      test::float_tensor("b", {0}, {})};
  t.push_back({"c", "U8", {3}, {1, 2, 3}});
  s.push_back(test::write_safetensors(t, {{"format", "aimppi-garpm"}, {"k", "v"}}));
  return s;
}

// Offsets of the digit runs in the JSON header (candidates for number edits).
std::vector<std::pair<std::size_t, std::size_t>> numbers(const Bytes& b) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  if (b.size() < 8) return out;
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | b[i];
  const std::size_t end = std::min<std::size_t>(b.size(), 8 + std::min<std::uint64_t>(n, b.size()));
  for (std::size_t i = 8; i < end;) {
    if (b[i] >= '0' && b[i] <= '9') {
      std::size_t j = i;
      while (j < end && b[j] >= '0' && b[j] <= '9') ++j;
      out.push_back({i, j});
      i = j;
    } else {
      ++i;
    }
  }
  return out;
}

Bytes mutate(const Bytes& in, const std::vector<Bytes>& pool, std::mt19937_64& rng) {
  Bytes b = in;
  auto pick = [&](std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng() % n); };
  const int edits = 1 + static_cast<int>(rng() % 3);
  for (int e = 0; e < edits; ++e) {
    switch (rng() % 8) {
      case 0:  // bit flip
        if (!b.empty()) b[pick(b.size())] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        break;
      case 1: {  // a JSON-significant character
        static const char kChars[] = "{}[],:\"0123456789-eE. FIU";
        if (!b.empty())
          b[pick(b.size())] = static_cast<std::uint8_t>(kChars[pick(sizeof(kChars) - 1)]);
        break;
      }
      case 2:  // truncate
        b.resize(pick(b.size() + 1));
        break;
      case 3: {  // append junk
        const std::size_t n = pick(64);
        for (std::size_t i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(rng()));
        break;
      }
      case 4:
      case 5: {  // replace a number in the header
        const auto nums = numbers(b);
        if (nums.empty()) break;
        const auto [s, t] = nums[pick(nums.size())];
        static const char* kValues[] = {
            "0",  "1",     "7",  "4294967296", "18446744073709551615", "99999999999999999999999",
            "-1", "1e300", "3.5"};
        const std::string v = rng() % 2 ? kValues[pick(9)] : std::to_string(rng() % 100000);
        Bytes out(b.begin(), b.begin() + s);
        out.insert(out.end(), v.begin(), v.end());
        out.insert(out.end(), b.begin() + t, b.end());
        // Keep the header length consistent half of the time.
        if (rng() % 2 && out.size() >= 8) {
          std::uint64_t n = 0;
          for (int i = 7; i >= 0; --i) n = (n << 8) | b[i];
          n += v.size() - (t - s);
          for (int i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(n >> (8 * i));
        }
        b.swap(out);
        break;
      }
      case 6:  // header length
        if (b.size() >= 8) {
          const std::uint64_t v = rng() % 4 == 0 ? rng() : rng() % (b.size() + 16);
          for (int i = 0; i < 8; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
        }
        break;
      case 7: {  // splice with another seed
        const Bytes& o = pool[pick(pool.size())];
        const std::size_t cut = pick(std::min(b.size(), o.size()) + 1);
        Bytes out(b.begin(), b.begin() + std::min(cut, b.size()));
        out.insert(out.end(), o.begin() + std::min(cut, o.size()), o.end());
        b.swap(out);
        break;
      }
    }
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  long iterations = 2000;
  std::uint64_t seed = 1;
  std::vector<std::string> files;
  std::string write_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--iterations" && i + 1 < argc) {
      iterations = std::atol(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--write-seeds" && i + 1 < argc) {
      write_dir = argv[++i];
    } else {
      files.push_back(a);
    }
  }
  std::vector<Bytes> pool = seeds();
  if (!write_dir.empty()) {
    for (std::size_t i = 0; i < pool.size(); ++i) {
      const std::string path = write_dir + "/seed" + std::to_string(i) + ".safetensors";
      if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
        std::fwrite(pool[i].data(), 1, pool[i].size(), f);
        std::fclose(f);
      } else {
        std::fprintf(stderr, "cannot write %s\n", path.c_str());
        return 2;
      }
    }
  }
  for (const std::string& f : files) {
    Bytes b;
    if (!aimppi::engine::read_file_bytes(f, &b).is_ok()) {
      std::fprintf(stderr, "cannot read %s\n", f.c_str());
      return 2;
    }
    LLVMFuzzerTestOneInput(b.data(), b.size());
    pool.push_back(std::move(b));
  }
  for (const Bytes& b : pool) LLVMFuzzerTestOneInput(b.data(), b.size());
  std::mt19937_64 rng(seed);
  for (long i = 0; i < iterations; ++i) {
    const Bytes m = mutate(pool[static_cast<std::size_t>(rng() % pool.size())], pool, rng);
    LLVMFuzzerTestOneInput(m.data(), m.size());
  }
  std::printf("fuzz_loader_replay: %zu inputs replayed, %ld mutations, no crash\n", pool.size(),
              iterations);
  return 0;
}
