# tumbler::render — DEM snapshots -> the experiment's pictures (wall video, top views, section
# photos) through the calibration camera models, each with its ground truth (render.h), and the
# `tumbler render` job that writes them with their truth files (render_run.h). OpenCV in src/ only.
set(TUMBLER_RENDER_SOURCES
  src/common.cpp
  src/end_view.cpp
  src/render_run.cpp
  src/section_view.cpp
  src/top_view.cpp
  src/video.cpp
  src/wall_view.cpp
)
tumbler_library(render SOURCES ${TUMBLER_RENDER_SOURCES})
target_link_libraries(tumbler_render
  PUBLIC tumbler::core tumbler::calibration nlohmann_json::nlohmann_json
  PRIVATE tumbler::sim_measure ${OpenCV_LIBS} fmt::fmt)
target_include_directories(tumbler_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
