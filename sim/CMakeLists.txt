# The closed-loop simulator (target aimppi_sim). Depends on the public API only:
# aimppi_graph provides aimppi::Planner (for the planner controller) and, through
# aimppi_planner, aimppi::step_bicycle.
aimppi_library(aimppi_sim
  SOURCES geometry.cpp road.cpp agent.cpp scenario.cpp scenario_json.cpp policies.cpp
          policy_options.cpp stats.cpp replay.cpp replay_set.cpp panel.cpp
          planner_controller.cpp world.cpp metrics.cpp npz.cpp episode_io.cpp datagen.cpp
  DEPENDS aimppi_graph TBB::tbb
  PRIVATE_DEPENDS nlohmann_json::nlohmann_json)
# The .npz reader (fuzzed by fuzz/fuzz_npz.cpp; the simulator itself only writes).
target_sources(aimppi_sim PRIVATE npz_reader.cpp)
