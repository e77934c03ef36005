# Tests of the closed-loop simulator (target aimppi_sim).
aimppi_test(test_sim
  SOURCES test_idm.cpp test_geometry.cpp test_agents.cpp test_metrics.cpp test_scenario.cpp
          test_episode.cpp test_stats.cpp test_replay.cpp test_replay_set.cpp
  LIBS aimppi_sim)
target_compile_definitions(test_sim PRIVATE
  AIMPPI_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

# The planner with the shipped predictor in closed loop (slower: its own binary).
aimppi_test(test_sim_planner SOURCES test_planner_behaviour.cpp
  LIBS aimppi_sim nlohmann_json::nlohmann_json)
target_compile_definitions(test_sim_planner PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
