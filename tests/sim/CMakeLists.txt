# Tests of the closed-loop simulator (target aimppi_sim).
aimppi_test(test_sim
  SOURCES test_idm.cpp test_geometry.cpp test_agents.cpp test_metrics.cpp test_scenario.cpp
          test_episode.cpp
  LIBS aimppi_sim)
target_compile_definitions(test_sim PRIVATE
  AIMPPI_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
