// libFuzzer entry point of the model loader: any byte string must give a
// Status, never a crash, a hang or an out-of-bounds access. Shared by the
// libFuzzer target (clang -fsanitize=fuzzer) and the replay driver.
#include <cstddef>
#include <cstdint>

#include "engine/model_weights.hpp"
#include "engine/safetensors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  aimppi::engine::SafetensorsFile file;
  if (aimppi::engine::parse_safetensors(data, size, &file).is_ok()) {
    // Touch every tensor's first and last byte: offsets must be in range.
    volatile std::uint8_t sink = 0;
    for (const auto& t : file.tensors) {
      if (t.end > t.begin) sink = sink ^ t.data[0] ^ t.data[t.end - t.begin - 1];
    }
    (void)sink;
  }
  aimppi::engine::Model model;
  (void)aimppi::engine::Model::from_bytes(data, size, &model);
  return 0;
}
