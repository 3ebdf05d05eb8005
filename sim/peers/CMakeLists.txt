# tumbler::sim_peers — the bridge to the peers: LIGGGHTS deck export and dump import, STL meshes.
tumbler_library(sim_peers SOURCES
  src/liggghts_export.cpp
  src/liggghts_import.cpp
  src/stl_mesh.cpp
)
target_link_libraries(tumbler_sim_peers
  PUBLIC tumbler::sim_scene
  PRIVATE PkgConfig::TOMLPP fmt::fmt)
