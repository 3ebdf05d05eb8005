# Benchmarks: Google Benchmark programs (bench/*.cpp, one executable each) and side-by-side
# scripts (bench/*.sh). Accuracy knobs print error and time together. Never run as tests.
set(TUMBLER_BENCH_SOURCES
  band_accuracy.cpp
  dem_throughput.cpp
  dem_timestep.cpp
  fit_accuracy.cpp
  make_wall_video.cpp
  observe_cost.cpp
  passes_sensitivity.cpp
  render_cost.cpp
  section_accuracy.cpp
  track_accuracy.cpp
  track_throughput.cpp
)
foreach(src ${TUMBLER_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE
    tumbler::core tumbler::calibration tumbler::imaging tumbler::render tumbler::sim tumbler::report
    benchmark::benchmark fmt::fmt ${OpenCV_LIBS} tumbler_hdf5)
  target_include_directories(${name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(${name} PRIVATE TUMBLER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
