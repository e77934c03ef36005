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
