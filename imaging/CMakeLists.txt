# tumbler::imaging — tracer detection/localisation/linking/passes, band profile fit,
# cross-section segmentation.
file(GLOB TUMBLER_IMAGING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
tumbler_library(imaging SOURCES ${TUMBLER_IMAGING_SOURCES})
target_link_libraries(tumbler_imaging
  PUBLIC tumbler::core tumbler::calibration
  PRIVATE ${OpenCV_LIBS} Ceres::ceres fmt::fmt)
target_include_directories(tumbler_imaging SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
