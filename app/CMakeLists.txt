# The `tumbler` command: a table of thin subcommands over the libraries (app/main.cpp).
file(GLOB TUMBLER_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cpp)
add_executable(tumbler ${TUMBLER_APP_SOURCES})
target_include_directories(tumbler PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tumbler PRIVATE
  tumbler::core tumbler::calibration tumbler::imaging tumbler::sim tumbler::report
  CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
