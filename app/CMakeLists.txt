# The command, as two executables built from the same main.cpp and command sources:
#   tumbler         core, sim, report: every command but the imaging ones, no OpenCV mapped
#                   (small start-up and peak memory for `tumbler sim`);
#   tumbler-vision  every command, OpenCV linked; `tumbler` execs it (same command line) for
#                   the imaging commands below (and fit-material, which pictures runs as the
#                   photos were taken), so users only ever call `tumbler`.
set(TUMBLER_VISION_COMMANDS track calibrate band section render repose fit_material)
set(TUMBLER_COMMAND_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/band.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/calibrate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/compare.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/drift.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/export.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/fit.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/fit_material.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/geometry.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/import.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/info.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/observe.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/render.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/repose.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/section.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/sim.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/track.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/commands/trajectory.cpp
)
set(TUMBLER_VISION_COMMAND_SOURCES)
foreach(c ${TUMBLER_VISION_COMMANDS})
  list(APPEND TUMBLER_VISION_COMMAND_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/commands/${c}.cpp)
endforeach()
list(REMOVE_ITEM TUMBLER_COMMAND_SOURCES ${TUMBLER_VISION_COMMAND_SOURCES})

# Compiled once, linked into both executables.
add_library(tumbler_app_commands OBJECT ${TUMBLER_COMMAND_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/vision_forward.cpp)
target_include_directories(tumbler_app_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tumbler_app_commands PUBLIC
  tumbler::core tumbler::sim tumbler::report CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
add_library(tumbler_app_vision_commands OBJECT ${TUMBLER_VISION_COMMAND_SOURCES})
target_link_libraries(tumbler_app_vision_commands PUBLIC
  tumbler_app_commands tumbler::calibration tumbler::imaging tumbler::render tumbler::material)

add_executable(tumbler main.cpp)
target_link_libraries(tumbler PRIVATE tumbler_app_commands)

add_executable(tumbler-vision main.cpp)
target_compile_definitions(tumbler-vision PRIVATE TUMBLER_APP_VISION)
target_link_libraries(tumbler-vision PRIVATE tumbler_app_commands tumbler_app_vision_commands)

# Building `tumbler` builds the binary it hands the imaging commands to.
add_dependencies(tumbler tumbler-vision)
install(TARGETS tumbler tumbler-vision RUNTIME DESTINATION bin)
