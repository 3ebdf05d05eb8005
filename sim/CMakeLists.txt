# tumbler::sim — the DEM engine (model, state, step), scenes, observers.
# No OpenCV, no calibration: `tumbler sim` maps neither (app/CMakeLists.txt).
file(GLOB TUMBLER_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
tumbler_library(sim SOURCES ${TUMBLER_SIM_SOURCES})
target_link_libraries(tumbler_sim
  PUBLIC tumbler::core
  PRIVATE OpenMP::OpenMP_CXX PkgConfig::TOMLPP fmt::fmt)
