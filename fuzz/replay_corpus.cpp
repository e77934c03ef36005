// Deterministic replay driver shared by the fuzz targets, built with any
// compiler so that CTest runs every target in every build (and under the
// sanitizers in CI): replays each corpus file given (files, or folders read
// whole), then feeds seeded mutations of them (bit flips, byte edits,
// truncations, insertions, duplicated runs, splices) to
// LLVMFuzzerTestOneInput. The libFuzzer targets use the same entry point.
//
//   <target>_replay [--iterations N] [--seed S] PATH...
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) __attribute__((weak));

namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes mutate(const Bytes& in, const std::vector<Bytes>& pool, std::mt19937_64& rng) {
  Bytes b = in;
  auto pick = [&](std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng() % n); };
  static const char kChars[] = "{}[],:\"0123456789-eE.ntfaul \n\\";
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits; ++e) {
    switch (rng() % 7) {
      case 0:  // bit flip
        if (!b.empty()) b[pick(b.size())] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        break;
      case 1:  // a byte: random or syntax-significant
        if (!b.empty()) {
          b[pick(b.size())] = rng() % 2
                                  ? static_cast<std::uint8_t>(rng())
                                  : static_cast<std::uint8_t>(kChars[pick(sizeof(kChars) - 1)]);
        }
        break;
      case 2:  // truncate
        b.resize(pick(b.size() + 1));
        break;
      case 3: {  // insert random bytes
        const std::size_t at = pick(b.size() + 1), n = 1 + pick(16);
        Bytes ins(n);
        for (auto& c : ins) c = static_cast<std::uint8_t>(rng());
        b.insert(b.begin() + static_cast<long>(at), ins.begin(), ins.end());
        break;
      }
      case 4: {  // duplicate a run
        if (b.empty()) break;
        const std::size_t from = pick(b.size()),
                          n = 1 + pick(std::min<std::size_t>(64, b.size() - from));
        const Bytes run(b.begin() + static_cast<long>(from),
                        b.begin() + static_cast<long>(from + n));
        b.insert(b.begin() + static_cast<long>(pick(b.size() + 1)), run.begin(), run.end());
        break;
      }
      case 5: {  // erase a run
        if (b.empty()) break;
        const std::size_t from = pick(b.size()),
                          n = 1 + pick(std::min<std::size_t>(64, b.size() - from));
        b.erase(b.begin() + static_cast<long>(from), b.begin() + static_cast<long>(from + n));
        break;
      }
      case 6: {  // splice with another input
        const Bytes& o = pool[pick(pool.size())];
        const std::size_t cut = pick(std::min(b.size(), o.size()) + 1);
        Bytes out(b.begin(), b.begin() + static_cast<long>(std::min(cut, b.size())));
        out.insert(out.end(), o.begin() + static_cast<long>(std::min(cut, o.size())), o.end());
        b.swap(out);
        break;
      }
    }
  }
  return b;
}

bool read(const std::filesystem::path& p, Bytes* out) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return false;
  out->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (LLVMFuzzerInitialize != nullptr) LLVMFuzzerInitialize(&argc, &argv);
  long iterations = 2000;
  std::uint64_t seed = 1;
  std::vector<Bytes> pool;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--iterations" && i + 1 < argc) {
      iterations = std::atol(argv[++i]);
      continue;
    }
    if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
      continue;
    }
    std::vector<std::filesystem::path> files;
    if (std::filesystem::is_directory(a)) {
      for (const auto& e : std::filesystem::directory_iterator(a)) {
        if (e.is_regular_file()) files.push_back(e.path());
      }
    } else {
      files.push_back(a);
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      Bytes b;
      if (!read(f, &b)) {
        std::fprintf(stderr, "cannot read %s\n", f.string().c_str());
        return 2;
      }
      LLVMFuzzerTestOneInput(b.data(), b.size());
      pool.push_back(std::move(b));
    }
  }
  if (pool.empty()) {
    std::fprintf(stderr, "no corpus given\n");
    return 2;
  }
  std::mt19937_64 rng(seed);
  for (long i = 0; i < iterations; ++i) {
    const Bytes m = mutate(pool[static_cast<std::size_t>(rng() % pool.size())], pool, rng);
    LLVMFuzzerTestOneInput(m.data(), m.size());
  }
  std::printf("%s: %zu corpus inputs replayed, %ld mutations, no crash\n", argv[0], pool.size(),
              iterations);
  return 0;
}
