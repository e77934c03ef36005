# MPPI components (target aimppi_planner): vehicle model, options, route
# preparation and the sampling core whose stages the flow graph runs.
aimppi_library(aimppi_planner
  SOURCES status.cpp dynamics.cpp options.cpp route.cpp mppi_core.cpp fallback.cpp
  DEPENDS aimppi_kernels)
