# tumbler::sim — the DEM engine (model, state, step), scenes, observers.
# No OpenCV, no calibration: `tumbler sim` maps neither (app/CMakeLists.txt).
file(GLOB TUMBLER_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
tumbler_library(sim SOURCES ${TUMBLER_SIM_SOURCES})
target_link_libraries(tumbler_sim
  PUBLIC tumbler::core
  PRIVATE OpenMP::OpenMP_CXX PkgConfig::TOMLPP fmt::fmt)
# The engine's loops call std::sqrt on values >= 0: without errno the compiler emits sqrtsd alone
# (no domain-check branch per contact); results are the same bits.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/step.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
# The contact laws four at a time: AVX2 without FMA (same bits as plain doubles), called only
# where the processor has AVX2.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/pair_kernel_avx2.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mno-fma;-ffp-contract=off;-fno-math-errno")
