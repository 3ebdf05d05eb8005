# tumbler::report — experiment-vs-simulation comparison, figures, HTML report.
file(GLOB TUMBLER_REPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
tumbler_library(report SOURCES ${TUMBLER_REPORT_SOURCES})
target_link_libraries(tumbler_report PUBLIC tumbler::core PRIVATE fmt::fmt nlohmann_json::nlohmann_json)
