// libFuzzer entry point of the .npz reader (sim/npz_reader.cpp): any bytes
// give a Status; an accepted archive's arrays hold exactly prod(shape) items.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "aimppi/sim/npz_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<aimppi::sim::NpyArray> arrays;
  if (!aimppi::sim::read_npz(data, size, &arrays).is_ok()) {
    if (!arrays.empty()) __builtin_trap();
    return 0;
  }
  for (const auto& a : arrays) {
    std::size_t count = 1;
    for (std::size_t d : a.shape) count *= d;
    const std::size_t item = static_cast<std::size_t>(a.descr[2] - '0');  // 1, 2, 4 or 8
    if (a.data.size() != count * item) __builtin_trap();
  }
  return 0;
}
