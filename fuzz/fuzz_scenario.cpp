// libFuzzer entry point of the scenario JSON parser (sim::scenario_from_json):
// any text gives a Status; an accepted config writes back to JSON that parses
// to the same config and builds a scenario or names why not.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "aimppi/sim/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace aimppi::sim;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  ScenarioConfig config;
  // As a whole description, else as an override of a family's defaults
  // (what aimppi eval reads from --config-dir).
  if (!scenario_from_json(text, &config).is_ok() &&
      !scenario_from_json(text, default_config(ScenarioKind::kOnrampMerge), &config).is_ok()) {
    return 0;
  }
  const std::string again = scenario_to_json(config);
  ScenarioConfig reread;
  if (!scenario_from_json(again, &reread).is_ok()) __builtin_trap();  // its own output refused
  if (scenario_to_json(reread) != again) __builtin_trap();            // not a fixed point
  Scenario scenario;
  (void)build_scenario(config, &scenario);
  return 0;
}
