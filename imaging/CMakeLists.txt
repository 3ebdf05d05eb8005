# tumbler::imaging — tracer detection/localisation/linking/passes, band profile fit,
# cross-section segmentation.
set(TUMBLER_IMAGING_SOURCES
  src/band.cpp
  src/localize.cpp
  src/passes.cpp
  src/repose.cpp
  src/residence.cpp
  src/section.cpp
  src/sightings.cpp
  src/track_store.cpp
  src/tracker.cpp
  src/video_source.cpp
)
tumbler_library(imaging SOURCES ${TUMBLER_IMAGING_SOURCES})
target_link_libraries(tumbler_imaging
  PUBLIC tumbler::core tumbler::calibration
  PRIVATE ${OpenCV_LIBS} Ceres::ceres fmt::fmt)
target_include_directories(tumbler_imaging SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
