# MPPI components (target aimppi_planner): vehicle model, options, route
# preparation and the sampling core whose stages the flow graph runs.
aimppi_library(aimppi_planner
  SOURCES status.cpp dynamics.cpp options.cpp option_fields.cpp option_json.cpp route.cpp recovery.cpp mppi_core.cpp fallback.cpp
          clustering.cpp interaction.cpp interaction_scene.cpp interaction_risk.cpp
          interaction_diagnose.cpp ood.cpp scene_checks.cpp
  DEPENDS aimppi_engine)
target_include_directories(aimppi_planner PRIVATE ${AIMPPI_RANDOM123_INCLUDE_DIR})
