aimppi_test(test_planner_dynamics SOURCES test_dynamics.cpp LIBS aimppi_planner)
aimppi_test(test_planner_options SOURCES test_options.cpp LIBS aimppi_graph)
aimppi_test(test_planner_option_fields SOURCES test_option_fields.cpp
  LIBS aimppi_graph nlohmann_json::nlohmann_json)
aimppi_test(test_planner_core SOURCES test_core.cpp LIBS aimppi_planner)
aimppi_test(test_planner_closed_loop SOURCES test_closed_loop.cpp LIBS aimppi_graph)
# Its own executable: it replaces the global allocation functions to count.
aimppi_test(test_planner_allocations SOURCES test_allocations.cpp
  LIBS aimppi_graph nlohmann_json::nlohmann_json)
target_compile_definitions(test_planner_allocations PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
aimppi_test(test_planner_interaction SOURCES test_interaction.cpp LIBS aimppi_graph)
target_compile_definitions(test_planner_interaction PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
aimppi_test(test_planner_clustering SOURCES test_clustering.cpp LIBS aimppi_planner)
aimppi_test(test_planner_bad_inputs SOURCES test_bad_inputs.cpp LIBS aimppi_graph)
target_compile_definitions(test_planner_bad_inputs PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
aimppi_test(test_planner_threads SOURCES test_threads.cpp LIBS aimppi_graph)
target_compile_definitions(test_planner_threads PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Scenes outside the training ranges (copies of the shipped model with ranges).
aimppi_test(test_planner_ood SOURCES test_ood.cpp LIBS aimppi_graph nlohmann_json::nlohmann_json)
target_compile_definitions(test_planner_ood PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The response to flagged agents: worst-case paths and stop samples.
aimppi_test(test_planner_ood_response SOURCES test_ood_response.cpp
  LIBS aimppi_graph nlohmann_json::nlohmann_json)
target_compile_definitions(test_planner_ood_response PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Recovery from a stop off the path's heading.
aimppi_test(test_planner_recovery SOURCES test_recovery.cpp LIBS aimppi_graph)
