# The predictor engine (target aimppi_engine): model file loader, tokens, map
# segments, the network and the batched sampler. The dense kernels are built
# once per instruction set (dense_<isa>.cpp) and chosen at run time; only
# those translation units get ISA flags.
set(_sources
  safetensors.cpp
  model_weights.cpp
  tokens.cpp
  map_tokens.cpp
  predictor.cpp
  sampler.cpp
  dense_dispatch.cpp
  dense_baseline.cpp)

set(_dense_defs "")
if(AIMPPI_SIMD AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  list(APPEND _sources dense_avx2.cpp dense_avx512.cpp dense_avx512bf16.cpp)
  set_source_files_properties(dense_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(dense_avx512.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512cd;-mavx512bw;-mavx512dq;-mavx512vl;-mfma;-mavx2")
  # The bf16 linear kernel (used only when the CPU reports AVX512_BF16 and
  # the prediction options ask for it).
  set_source_files_properties(dense_avx512bf16.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx512bf16;-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mfma;-mavx2")
  set(_dense_defs AIMPPI_ENGINE_X86_ISA=1)
endif()
# `#pragma omp simd` (vectorised reductions) without the OpenMP runtime.
set_property(SOURCE dense_baseline.cpp dense_avx2.cpp dense_avx512.cpp APPEND PROPERTY
  COMPILE_OPTIONS "-fopenmp-simd")

aimppi_library(aimppi_engine
  SOURCES ${_sources}
  DEPENDS aimppi_kernels
  PRIVATE_DEPENDS Eigen3::Eigen nlohmann_json::nlohmann_json TBB::tbb)
target_include_directories(aimppi_engine PRIVATE ${AIMPPI_RANDOM123_INCLUDE_DIR})
target_compile_definitions(aimppi_engine PRIVATE ${_dense_defs})
