# Tests of the numerical kernels: every usable SIMD variant against the
# scalar reference, plus reference tests that do not involve SIMD.
aimppi_test(test_kernels_noise SOURCES test_noise.cpp LIBS aimppi_kernels)
aimppi_test(test_kernels_rollout SOURCES test_rollout.cpp LIBS aimppi_kernels)
aimppi_test(test_kernels_polyline SOURCES test_polyline.cpp LIBS aimppi_kernels)
aimppi_test(test_kernels_tracking SOURCES test_tracking.cpp LIBS aimppi_kernels)
aimppi_test(test_kernels_weights SOURCES test_weights.cpp LIBS aimppi_kernels)
aimppi_test(test_kernels_dispatch SOURCES test_dispatch.cpp LIBS aimppi_kernels)
aimppi_test(test_kernels_disk SOURCES test_disk.cpp LIBS aimppi_kernels)
aimppi_test(test_kernels_risk SOURCES test_risk.cpp LIBS aimppi_kernels)
aimppi_test(test_kernels_risk_path SOURCES test_risk_path.cpp LIBS aimppi_kernels)

# The per-ISA translation units keep their code apart: no weak function of
# one is defined in another object (check_isa_symbols.py says why).
find_program(AIMPPI_NM nm)
if(AIMPPI_NM AND TARGET aimppi_kernels AND TARGET aimppi_engine)
  add_test(NAME isa_symbols_apart
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_isa_symbols.py
                   "$<TARGET_OBJECTS:aimppi_kernels>" "$<TARGET_OBJECTS:aimppi_engine>")
  set_tests_properties(isa_symbols_apart PROPERTIES LABELS unit TIMEOUT 120)
endif()
