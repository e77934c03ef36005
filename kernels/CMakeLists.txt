# Leaf numerical kernels (target aimppi_kernels): scalar references plus one
# translation unit per x86 instruction set, each compiled with its own flags.
# Only these TUs get ISA flags; the rest of aimppi builds for the baseline ISA.
set(_sources
  scalar_noise.cpp
  scalar_rollout.cpp
  scalar_polyline.cpp
  scalar_tracking.cpp
  scalar_weights.cpp
  scalar_disk.cpp
  scalar_risk.cpp
  scalar_table.cpp
  cpu_features.cpp
  dispatch.cpp)

set(_isa_defs "")
if(AIMPPI_SIMD AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  set(_isa_sse2 simd_sse2.cpp)
  set(_isa_avx2 simd_avx2.cpp)
  set(_isa_avx512 simd_avx512.cpp)
  list(APPEND _sources ${_isa_sse2} ${_isa_avx2} ${_isa_avx512})
  # The SIMD TUs are optimised in every configuration: at -O0, xsimd 8.1's
  # AVX-512BW code does not compile with GCC 12 (immediate-operand intrinsics
  # become macros), and trivial std:: inline functions would be emitted with
  # these ISA flags as weak symbols that baseline code could end up calling.
  set(_isa_opt "$<$<NOT:$<CONFIG:Release,RelWithDebInfo,MinSizeRel>>:-O2>")
  set_source_files_properties(${_isa_sse2} PROPERTIES COMPILE_OPTIONS "-msse2;${_isa_opt}")
  set_source_files_properties(${_isa_avx2} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;${_isa_opt}")
  set_source_files_properties(${_isa_avx512} PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512cd;-mavx512bw;-mavx512dq;-mavx512vl;-mfma;-mavx2;${_isa_opt}")
  set(_isa_defs AIMPPI_HAVE_X86_SIMD=1)
endif()

aimppi_library(aimppi_kernels
  SOURCES ${_sources}
  PRIVATE_DEPENDS xsimd)
target_include_directories(aimppi_kernels PRIVATE ${AIMPPI_RANDOM123_INCLUDE_DIR})
target_compile_definitions(aimppi_kernels PRIVATE ${_isa_defs})
# No FMA contraction in any kernel TU: the SIMD variants mirror the scalar
# operation order so that clamped states, effective controls, polyline
# distances and the tracking window are bit-identical across variants (FMAs
# are used where written explicitly, e.g. xsimd::fma and inside xsimd's math).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(aimppi_kernels PRIVATE -ffp-contract=off)
endif()
