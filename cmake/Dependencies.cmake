# Every find_package of the project, in one place (COLMAP habit).
# All come from Debian 12 packages; scripts/setup.sh installs them.
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)                 # libeigen3-dev
find_package(Ceres REQUIRED)                                # libceres-dev
find_package(HDF5 REQUIRED COMPONENTS C)                    # libhdf5-dev
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)  # libopencv-dev
find_package(Boost 1.74 REQUIRED)                           # libboost-math-dev (header-only)
find_package(fmt REQUIRED)                                  # libfmt-dev
find_package(nlohmann_json 3 REQUIRED)                      # nlohmann-json3-dev
find_package(CLI11 REQUIRED)                                # libcli11-dev
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)  # libtomlplusplus-dev
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt_cxx>=2.7)  # libnlopt-cxx-dev (its CMake config clashes with libnlopt-dev's)
if(TUMBLER_BUILD_TESTS)
  find_package(GTest REQUIRED)                              # libgtest-dev, libgmock-dev
endif()
if(TUMBLER_BUILD_BENCH)
  find_package(benchmark REQUIRED)                          # libbenchmark-dev
endif()

# HDF5 as one imported target, whatever the FindHDF5 version provides.
if(NOT TARGET tumbler_hdf5)
  add_library(tumbler_hdf5 INTERFACE)
  target_include_directories(tumbler_hdf5 SYSTEM INTERFACE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
  target_link_libraries(tumbler_hdf5 INTERFACE ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
  target_compile_definitions(tumbler_hdf5 INTERFACE ${HDF5_DEFINITIONS} H5_USE_110_API)
endif()

# Helper: tumbler_library(name SOURCES ...) makes tumbler_<name> with alias tumbler::<name>,
# public headers in <name>/include.
function(tumbler_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  add_library(tumbler_${name} STATIC ${ARG_SOURCES})
  add_library(tumbler::${name} ALIAS tumbler_${name})
  target_include_directories(tumbler_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_features(tumbler_${name} PUBLIC cxx_std_20)
endfunction()
