aimppi_test(test_planner_dynamics SOURCES test_dynamics.cpp LIBS aimppi_planner)
aimppi_test(test_planner_options SOURCES test_options.cpp LIBS aimppi_graph)
aimppi_test(test_planner_core SOURCES test_core.cpp LIBS aimppi_planner)
aimppi_test(test_planner_closed_loop SOURCES test_closed_loop.cpp LIBS aimppi_graph)
# Its own executable: it replaces the global allocation functions to count.
aimppi_test(test_planner_allocations SOURCES test_allocations.cpp LIBS aimppi_graph)
