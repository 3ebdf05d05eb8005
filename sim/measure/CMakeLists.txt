# tumbler::sim_measure — what a snapshot shows (free surface, section cut, surface band, velocity
# field, mean trajectory); depends on core only.
tumbler_library(sim_measure SOURCES
  src/free_surface.cpp
  src/run_trajectory.cpp
  src/section_cut.cpp
  src/surface_band.cpp
  src/velocity_field.cpp
)
target_link_libraries(tumbler_sim_measure
  PUBLIC tumbler::core
  PRIVATE fmt::fmt)
