# tumbler::sim_run — a scene's run (run.h): settle, rotation loop with the observers inline,
# checkpoints and resume, the run file.
tumbler_library(sim_run SOURCES
  src/checkpoint.cpp
  src/run.cpp
)
target_link_libraries(tumbler_sim_run
  PUBLIC tumbler::sim_observe
  PRIVATE fmt::fmt)
