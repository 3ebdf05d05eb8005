# tumbler::sim_engine — the DEM engine (model, state, step, contact laws, neighbour lists, walls);
# depends on core only.
tumbler_library(sim_engine SOURCES
  src/contact_params.cpp
  src/force_blocks.cpp
  src/model.cpp
  src/neighbor_grid.cpp
  src/pair_kernel_avx2.cpp
  src/reference_forces.cpp
  src/state_guard.cpp
  src/step.cpp
)
target_link_libraries(tumbler_sim_engine
  PUBLIC tumbler::core
  PRIVATE OpenMP::OpenMP_CXX fmt::fmt)
# The engine's loops call std::sqrt on values >= 0: without errno the compiler emits sqrtsd alone
# (no domain-check branch per contact); results are the same bits.
set_source_files_properties(src/step.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
# The contact laws four at a time: AVX2 without FMA (same bits as plain doubles), called only
# where the processor has AVX2.
set_source_files_properties(src/pair_kernel_avx2.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mno-fma;-ffp-contract=off;-fno-math-errno")
