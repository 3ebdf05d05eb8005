# tumbler::sim — the DEM engine (model, state, step), scenes, observers.
# No OpenCV, no calibration: `tumbler sim` maps neither (app/CMakeLists.txt).
set(TUMBLER_SIM_SOURCES
  src/checkpoint.cpp
  src/contact_params.cpp
  src/fill.cpp
  src/fill_match.cpp
  src/force_blocks.cpp
  src/free_surface.cpp
  src/liggghts_export.cpp
  src/liggghts_import.cpp
  src/model.cpp
  src/neighbor_grid.cpp
  src/observe_band.cpp
  src/observe_common.cpp
  src/observe_field.cpp
  src/observe_file.cpp
  src/observe_free_surface.cpp
  src/observe_passes.cpp
  src/observe_residence.cpp
  src/observe_sections.cpp
  src/pair_kernel_avx2.cpp
  src/reference_forces.cpp
  src/rough_wall.cpp
  src/run.cpp
  src/scene_loader.cpp
  src/section_cut.cpp
  src/state_guard.cpp
  src/step.cpp
  src/stl_mesh.cpp
  src/surface_band.cpp
  src/run_trajectory.cpp
  src/velocity_field.cpp
)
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
