# GoogleTest suites: tests/<folder>/*.cpp -> tumbler_<folder>_tests, one per library, plus the
# end-to-end CLI suite (tests/cli) that runs the built `tumbler` binary.
# Labels: "unit" (fast library tests, also run under ASan+UBSan), "cli" (end to end),
# "slow" (physics runs of tens of seconds; not under the sanitizers).
include(GoogleTest)

# tumbler_test_suite(folder label SOURCES a.cpp ... LIBS lib ...): one executable per folder,
# its sources named relative to the folder.
function(tumbler_test_suite folder label)
  cmake_parse_arguments(PARSE_ARGV 2 T "" "" "SOURCES;LIBS")
  list(TRANSFORM T_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/)
  set(srcs ${T_SOURCES})
  set(target tumbler_${folder}_tests)
  add_executable(${target} ${srcs})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE GTest::gtest GTest::gmock GTest::gtest_main ${T_LIBS})
  target_compile_definitions(${target} PRIVATE
    TUMBLER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TUMBLER_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${label})
endfunction()

tumbler_test_suite(core unit
  SOURCES
  band_peak_test.cpp
  geometry_test.cpp
  harden_test.cpp
  meta_value_test.cpp
  peak_fit_test.cpp
  stats_test.cpp
  step_time_test.cpp
  store_test.cpp
  wall_cycle_test.cpp
  LIBS tumbler::core tumbler_hdf5 fmt::fmt)
tumbler_test_suite(calibration unit
  SOURCES
  chessboard_test.cpp
  top_view_test.cpp
  wall_camera_test.cpp
  LIBS tumbler::calibration ${OpenCV_LIBS} fmt::fmt)
tumbler_test_suite(imaging unit
  SOURCES
  band_test.cpp
  localize_test.cpp
  passes_cycle_test.cpp
  repose_test.cpp
  section_test.cpp
  subpixel_test.cpp
  track_test.cpp
  track_video_test.cpp
  LIBS tumbler::imaging ${OpenCV_LIBS} fmt::fmt)
tumbler_test_suite(sim unit
  SOURCES
  checkpoint_damage_test.cpp
  contact_laws_test.cpp
  contact_params_test.cpp
  energy_test.cpp
  fill_test.cpp
  impact_test.cpp
  liggghts_import_test.cpp
  observe_free_surface_test.cpp
  observe_passes_rough_test.cpp
  observe_passes_test.cpp
  observe_residence_test.cpp
  observe_run_test.cpp
  pair_loop_test.cpp
  paper_scenes_test.cpp
  resume_test.cpp
  run_test.cpp
  scene_doc_test.cpp
  scene_test.cpp
  section_cut_test.cpp
  sliding_test.cpp
  state_guard_test.cpp
  stl_mesh_test.cpp
  surface_band_test.cpp
  run_trajectory_test.cpp
  velocity_field_test.cpp
  walls_test.cpp
  LIBS tumbler::sim tumbler_hdf5 fmt::fmt)
tumbler_test_suite(material unit
  SOURCES
  estimate_test.cpp
  search_test.cpp
  surrogate_test.cpp
  vary_test.cpp
  LIBS tumbler::material tumbler::sim fmt::fmt)
tumbler_test_suite(report unit
  SOURCES
  compare_test.cpp
  paper_results_test.cpp
  paper_test.cpp
  report_test.cpp
  LIBS tumbler::report fmt::fmt nlohmann_json::nlohmann_json)
tumbler_test_suite(render unit
  SOURCES
  end_view_test.cpp
  render_test.cpp
  tracer_size_test.cpp
  tracers_test.cpp
  video_disk_full_test.cpp
  LIBS tumbler::render tumbler::sim tumbler::imaging tumbler::core ${OpenCV_LIBS} fmt::fmt)
tumbler_test_suite(cli cli
  SOURCES
  app_split_test.cpp
  bad_input_harden_cli_test.cpp
  band_section_calibrate_test.cpp
  browser_report_test.cpp
  compare_cli_test.cpp
  disk_full_cli_test.cpp
  files_cli_test.cpp
  fit_cli_test.cpp
  fit_material_cli_test.cpp
  geometry_cli_test.cpp
  liggghts_test.cpp
  observe_cli_test.cpp
  outputs_harden_cli_test.cpp
  render_cli_test.cpp
  scene_cli_test.cpp
  signals_harden_cli_test.cpp
  sim_cli_test.cpp
  store_cli_test.cpp
  track_cli_test.cpp
  LIBS nlohmann_json::nlohmann_json tumbler_hdf5 tumbler::core)
if(TARGET tumbler_cli_tests)
  add_dependencies(tumbler_cli_tests tumbler)
  target_compile_definitions(tumbler_cli_tests PRIVATE TUMBLER_BIN="$<TARGET_FILE:tumbler>")
endif()
# Slow physics suite (tests/slow): real DEM runs asserting the paper's numbers.
# The closed-loop tests render the runs and track them back: render, imaging and report too.
tumbler_test_suite(slow slow
  SOURCES
  closed_loop_test.cpp
  cylinder_null_test.cpp
  drift_physics_test.cpp
  fill_match_test.cpp
  repose_test.cpp
  settled_bed_test.cpp
  LIBS tumbler::sim tumbler::core tumbler::render tumbler::imaging tumbler::report ${OpenCV_LIBS} tumbler_hdf5 fmt::fmt)
# Formatting: every tracked C++ file as .clang-format says (scripts/check_format.sh).
add_test(NAME Style.ClangFormat COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)
set_tests_properties(Style.ClangFormat PROPERTIES LABELS style)
