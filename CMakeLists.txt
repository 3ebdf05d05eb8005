cmake_minimum_required(VERSION 3.25)
project(tumbler VERSION 0.1.0 LANGUAGES C CXX)

# Layers, read bottom-up: core <- calibration <- imaging ; core <- sim ; core <- report ;
# core, calibration, sim <- render ; core, sim, report, render, imaging <- material (the fit) ;
# app: `tumbler` links core, sim, report (no OpenCV); `tumbler-vision` links them all.
# Each folder is one library target tumbler::<folder>; sim/ is six (sim/CMakeLists.txt).
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

option(TUMBLER_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(TUMBLER_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TUMBLER_BUILD_BENCH "Build the benchmarks in bench/" ON)

option(TUMBLER_WERROR "Treat compiler warnings as errors (the test and CI builds)" OFF)

add_compile_options(-Wall -Wextra -Wshadow -Wpedantic)
if(TUMBLER_WERROR)
  add_compile_options(-Werror)
endif()
if(TUMBLER_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/Dependencies.cmake)

set(TUMBLER_VERSION_STRING "${PROJECT_VERSION}")

add_subdirectory(core)
add_subdirectory(calibration)
add_subdirectory(imaging)
add_subdirectory(sim)
add_subdirectory(report)
add_subdirectory(render)
add_subdirectory(material)
add_subdirectory(app)

if(TUMBLER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TUMBLER_BUILD_BENCH)
  add_subdirectory(bench)
endif()
