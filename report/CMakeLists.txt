# tumbler::report — experiment-vs-simulation comparison, figures, HTML report.
set(TUMBLER_REPORT_SOURCES
  src/bench.cpp
  src/compare.cpp
  src/drift_stats.cpp
  src/figure_data.cpp
  src/paper_values.cpp
  src/path_namer.cpp
  src/report.cpp
  src/seed_spread.cpp
  src/tumbler_meta.cpp
)
# figures.py is compiled into the library (EmbeddedFigureScript) so the binary needs no source tree.
set(TUMBLER_FIGURE_SCRIPT_CPP ${CMAKE_CURRENT_BINARY_DIR}/figures_script.cpp)
add_custom_command(
  OUTPUT ${TUMBLER_FIGURE_SCRIPT_CPP}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/figures.py
          -DOUTPUT=${TUMBLER_FIGURE_SCRIPT_CPP} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_script.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/figures.py ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_script.cmake
  COMMENT "Embedding report/figures.py")
tumbler_library(report SOURCES ${TUMBLER_REPORT_SOURCES} ${TUMBLER_FIGURE_SCRIPT_CPP})
target_link_libraries(tumbler_report PUBLIC tumbler::core
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json PkgConfig::TOMLPP Boost::boost)
