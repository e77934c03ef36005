# The flow graph of one cycle (graph/cycle_graph.hpp) on its own: the two
# stages wired by it, against the public Planner built on it.
aimppi_test(test_graph_cycle SOURCES test_cycle_graph.cpp LIBS aimppi_graph)
target_compile_definitions(test_graph_cycle PRIVATE AIMPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
