# The planning cycle as a oneTBB flow graph (target aimppi_graph), and the
# public aimppi::Planner built on it.
aimppi_library(aimppi_graph
  SOURCES cycle_graph.cpp planner.cpp
  DEPENDS aimppi_planner TBB::tbb)
