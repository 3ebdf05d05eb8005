# tumbler::sim — the simulation side, one library per job (read bottom-up; each folder has its
# own include/tumbler/sim/ headers and src/):
#   engine   the DEM engine: model, state, step, contact laws, neighbour lists, walls (core only)
#   measure  what a snapshot shows: free surface, section cut, surface band, velocity field and
#            mean trajectory (core only: the renderer uses the section cut without the engine)
#   scene    scenes: the TOML loader, filling and settling a tumbler, the rough-wall monolayer
#   observe  the observers (inline in a run, or afterwards from its snapshots)
#   run      a scene's run: rotation loop, checkpoints, the run file
#   peers    the bridge to LIGGGHTS (deck export, dump import) and STL meshes
# tumbler::sim is all of them. No OpenCV, no calibration: `tumbler sim` maps neither.
add_subdirectory(engine)
add_subdirectory(measure)
add_subdirectory(scene)
add_subdirectory(observe)
add_subdirectory(run)
add_subdirectory(peers)
add_library(tumbler_sim INTERFACE)
add_library(tumbler::sim ALIAS tumbler_sim)
target_link_libraries(tumbler_sim INTERFACE
  tumbler::sim_engine tumbler::sim_measure tumbler::sim_scene tumbler::sim_observe tumbler::sim_run
  tumbler::sim_peers)
