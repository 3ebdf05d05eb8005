# tumbler::sim_observe — the observers: passes, residence, band, free surface, sections, field;
# inline in a run or afterwards from its snapshots (observer.h).
tumbler_library(sim_observe SOURCES
  src/observe_band.cpp
  src/observe_common.cpp
  src/observe_field.cpp
  src/observe_file.cpp
  src/observe_free_surface.cpp
  src/observe_passes.cpp
  src/observe_residence.cpp
  src/observe_sections.cpp
)
target_link_libraries(tumbler_sim_observe
  PUBLIC tumbler::sim_scene tumbler::sim_measure
  PRIVATE fmt::fmt)
