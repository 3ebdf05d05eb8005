# tumbler::core — units, tumbler geometry, peak fitter, statistics, HDF5/H5MD store.
# Public headers include Eigen at most; Ceres, HDF5 and Boost stay private.
set(TUMBLER_CORE_SOURCES
  src/atomic_file.cpp
  src/band_peak.cpp
  src/captured_stderr.cpp
  src/cleanup.cpp
  src/cycle.cpp
  src/geometry.cpp
  src/h5.cpp
  src/image_header.cpp
  src/input_file.cpp
  src/markup.cpp
  src/meta_value.cpp
  src/observations.cpp
  src/one_line.cpp
  src/outputs.cpp
  src/peak_fit.cpp
  src/peak_fit_start.cpp
  src/section_band.cpp
  src/stats.cpp
  src/step_time.cpp
  src/store.cpp
  src/tumbler_keys.cpp
)
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/tumbler/core/version.h @ONLY)
tumbler_library(core SOURCES ${TUMBLER_CORE_SOURCES})
target_include_directories(tumbler_core PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(tumbler_core
  PUBLIC Eigen3::Eigen
  PRIVATE Ceres::ceres tumbler_hdf5 Boost::boost fmt::fmt)
# The commit the build is from (kCommit in tumbler/core/build_commit.h), checked at every build.
set(TUMBLER_BUILD_COMMIT_H ${CMAKE_CURRENT_BINARY_DIR}/include/tumbler/core/build_commit.h)
add_custom_target(tumbler_build_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${TUMBLER_BUILD_COMMIT_H}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_commit.cmake
  BYPRODUCTS ${TUMBLER_BUILD_COMMIT_H}
  COMMENT "" VERBATIM)
add_dependencies(tumbler_core tumbler_build_commit)
