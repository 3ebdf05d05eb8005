# tumbler::sim_scene — scenes: the TOML loader, filling and settling a tumbler bed (matched to the
# fill), the rough-wall monolayer.
tumbler_library(sim_scene SOURCES
  src/fill.cpp
  src/fill_match.cpp
  src/rough_wall.cpp
  src/scene_loader.cpp
)
target_link_libraries(tumbler_sim_scene
  PUBLIC tumbler::sim_engine
  PRIVATE PkgConfig::TOMLPP fmt::fmt)
