// Test helper: copies of the shipped model with chosen "training_ranges" in
// its safetensors metadata (docs/planner.md, "Outside the training ranges"),
// or without any, so that the range-check tests do not depend on what the
// shipped file carries. Only the JSON header is rewritten; the tensors'
// bytes and offsets (relative to the data region) are copied unchanged.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "planner/road_scene.hpp"

namespace aimppi::testing {

// The figures of a "training_ranges" JSON (version 1); the defaults hold
// every scene of road_scene.hpp.
struct Ranges {
  double radius = 60.0;                                // m
  double agent_speed_lo = 0.0, agent_speed_hi = 17.0;  // m/s
  double ego_speed_lo = 0.0, ego_speed_hi = 17.0;      // m/s
  double distance_max = 59.0;                          // m
  double gap_min = 5.0;                                // m
  int agents_max = 8;

  std::string json() const {
    return nlohmann::json{{"version", 1},
                          {"agent_radius", radius},
                          {"agent_speed", {agent_speed_lo, agent_speed_hi}},
                          {"ego_speed", {ego_speed_lo, ego_speed_hi}},
                          {"agent_distance_max", distance_max},
                          {"agent_gap_min", gap_min},
                          {"agents_max", agents_max}}
        .dump();
  }
};

// The shipped model with metadata "training_ranges" = ranges_json (none
// when empty), written to the temporary directory under a name unique to
// the process (CTest runs test cases in parallel) and removed with the
// object. path is "" when the shipped file cannot be read.
struct RangesModel {
  std::string path;

  RangesModel(const std::string& ranges_json, const std::string& name) {
    std::ifstream in(kModel, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
    if (bytes.size() < 8) return;
    std::uint64_t n = 0;
    for (int i = 0; i < 8; ++i) {
      n |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[i])) << (8 * i);
    }
    if (n > bytes.size() - 8) return;
    nlohmann::json header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + n);
    auto& meta = header["__metadata__"];
    if (ranges_json.empty()) {
      meta.erase("training_ranges");
    } else {
      meta["training_ranges"] = ranges_json;
    }
    std::string text = header.dump();
    while (text.size() % 8 != 0) text += ' ';
    const std::string file =
        (std::filesystem::temp_directory_path() /
         ("aimppi_" + std::to_string(::getpid()) + "_" + name + ".safetensors"))
            .string();
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    const std::uint64_t m = text.size();
    for (int i = 0; i < 8; ++i) out.put(static_cast<char>((m >> (8 * i)) & 0xff));
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.write(bytes.data() + 8 + n, static_cast<std::streamsize>(bytes.size() - 8 - n));
    if (out) path = file;
  }
  ~RangesModel() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove(path, ec);
  }
  RangesModel(const RangesModel&) = delete;
  RangesModel& operator=(const RangesModel&) = delete;
};

}  // namespace aimppi::testing
