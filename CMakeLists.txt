cmake_minimum_required(VERSION 3.25)
project(mocap VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(MOCAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MOCAP_BUILD_BENCH "Build the benchmarks in bench/" ON)
# Unity builds: a target's sources compiled up to eight to a translation unit, so that the
# Eigen, Ceres and GoogleTest templates they share are instantiated once per batch rather than
# once per file (docs/build.md has the measurement). OFF shows a file that does not compile on
# its own (a missing include, a helper that another file of the batch defined).
option(MOCAP_UNITY "Compile each target's sources in batches (a unity build)" ON)
if(MOCAP_UNITY)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()
if(MOCAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/MocapHelpers.cmake)
enable_testing()
include(GoogleTest)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Debian's mujocoConfig.cmake lists /usr/include/libqhull_r/ (absent unless libqhull-dev is
# installed), so the library is found directly.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_library(MUJOCO_LIBRARY NAMES mujoco REQUIRED)
add_library(mocap_mujoco INTERFACE)
target_include_directories(mocap_mujoco INTERFACE ${MUJOCO_INCLUDE_DIR})
target_link_libraries(mocap_mujoco INTERFACE ${MUJOCO_LIBRARY})
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
find_package(PNG REQUIRED)
find_package(Ceres REQUIRED)
# OpenCV: calib3d gives the calibration's first relative poses (essential matrix, RANSAC).
find_package(OpenCV REQUIRED COMPONENTS core calib3d imgproc imgcodecs)
# Aravis (GenICam cameras, and its fake GigE Vision camera); its .pc needs libusb-1.0-0-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
# OpenMPI: `mocap live --mpi`, the paper's camera nodes and server as ranks.
enable_language(C)  # FindMPI looks for the C bindings with the C compiler
find_package(MPI REQUIRED COMPONENTS C)
mocap_add_precompiled_headers()

add_subdirectory(core)
add_subdirectory(recon)
add_subdirectory(ik)
add_subdirectory(sim)
add_subdirectory(capture)
add_subdirectory(io)
add_subdirectory(figure_io)
add_subdirectory(solve)
add_subdirectory(stream)
add_subdirectory(report)
add_subdirectory(live)
add_subdirectory(view)
add_subdirectory(scenarios)
add_subdirectory(plan)
add_subdirectory(apps)
add_subdirectory(tests)
if(MOCAP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Every unit-labelled test binary: the sanitizer build compiles only these (scripts/test-all.sh).
get_property(unit_tests GLOBAL PROPERTY MOCAP_UNIT_TESTS)
add_custom_target(unit_tests)
add_dependencies(unit_tests ${unit_tests})
