# tumbler::calibration — camera models: chessboard intrinsics, top-view scale from the rim,
# the wall camera below the tumbler (two refractions through the acrylic shell).
set(TUMBLER_CALIBRATION_SOURCES
  src/chessboard.cpp
  src/circle_fit.cpp
  src/intrinsics.cpp
  src/outline.cpp
  src/raster.cpp
  src/top_view.cpp
  src/wall_camera.cpp
  src/wall_camera_io.cpp
)
tumbler_library(calibration SOURCES ${TUMBLER_CALIBRATION_SOURCES})
target_link_libraries(tumbler_calibration
  PUBLIC tumbler::core
  PRIVATE ${OpenCV_LIBS} Ceres::ceres fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(tumbler_calibration SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
