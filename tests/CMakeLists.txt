# GoogleTest suites: tests/<folder>/*.cpp -> tumbler_<folder>_tests, one per library, plus the
# end-to-end CLI suite (tests/cli) that runs the built `tumbler` binary.
# Labels: "unit" (fast library tests, also run under ASan+UBSan), "cli" (end to end),
# "slow" (physics runs of tens of seconds; not under the sanitizers).
include(GoogleTest)

function(tumbler_test_suite folder label)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  set(target tumbler_${folder}_tests)
  add_executable(${target} ${srcs})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE GTest::gtest GTest::gmock GTest::gtest_main ${ARGN})
  target_compile_definitions(${target} PRIVATE
    TUMBLER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TUMBLER_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${label})
endfunction()

tumbler_test_suite(core unit tumbler::core tumbler_hdf5 fmt::fmt)
tumbler_test_suite(calibration unit tumbler::calibration ${OpenCV_LIBS} fmt::fmt)
tumbler_test_suite(imaging unit tumbler::imaging ${OpenCV_LIBS} fmt::fmt)
tumbler_test_suite(sim unit tumbler::sim tumbler_hdf5 fmt::fmt)
tumbler_test_suite(report unit tumbler::report fmt::fmt nlohmann_json::nlohmann_json)
tumbler_test_suite(render unit tumbler::render tumbler::sim tumbler::imaging tumbler::core ${OpenCV_LIBS} fmt::fmt)
tumbler_test_suite(cli cli nlohmann_json::nlohmann_json tumbler_hdf5 tumbler::core)
if(TARGET tumbler_cli_tests)
  add_dependencies(tumbler_cli_tests tumbler)
  target_compile_definitions(tumbler_cli_tests PRIVATE TUMBLER_BIN="$<TARGET_FILE:tumbler>")
endif()
# Slow physics suite (tests/slow): real DEM runs asserting the paper's numbers.
# The closed-loop tests render the runs and track them back: render, imaging and report too.
tumbler_test_suite(slow slow tumbler::sim tumbler::core tumbler::render tumbler::imaging tumbler::report
                   ${OpenCV_LIBS} tumbler_hdf5 fmt::fmt)
