# tumbler::sim — the DEM engine (model, state, step), scenes, observers, renderer.
file(GLOB TUMBLER_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
tumbler_library(sim SOURCES ${TUMBLER_SIM_SOURCES})
target_link_libraries(tumbler_sim
  PUBLIC tumbler::core tumbler::calibration
  PRIVATE OpenMP::OpenMP_CXX PkgConfig::TOMLPP fmt::fmt ${OpenCV_LIBS})
target_include_directories(tumbler_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
