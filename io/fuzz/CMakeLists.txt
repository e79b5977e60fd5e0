# The marker file readers' libFuzzer targets, built apart from the main project (clang, ASan +
# UBSan) by scripts/fuzz-readers.sh:
#   cmake -S io/fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 && ninja -C build-fuzz
# Only the io sources the readers need are compiled (they use core/error.h and Eigen).
cmake_minimum_required(VERSION 3.25)
project(mocap_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang (-DCMAKE_CXX_COMPILER=clang++-14)")
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
get_filename_component(MOCAP_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

set(SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_library(marker_io STATIC
  ${MOCAP_ROOT}/io/marker_recording.cc ${MOCAP_ROOT}/io/marker_recording_text.cc
  ${MOCAP_ROOT}/io/markers_csv.cc ${MOCAP_ROOT}/io/c3d.cc ${MOCAP_ROOT}/io/c3d_reader.cc ${MOCAP_ROOT}/io/trc.cc)
target_include_directories(marker_io PUBLIC ${MOCAP_ROOT})
target_link_libraries(marker_io PUBLIC Eigen3::Eigen)
target_compile_options(marker_io PUBLIC ${SANITIZERS} -fsanitize=fuzzer-no-link -Wall -Wextra)
target_link_options(marker_io PUBLIC ${SANITIZERS})

# The BVH reader (motions in, and our figure.bvh read back) needs only core.
add_library(bvh_io STATIC ${MOCAP_ROOT}/sim/bvh.cc)
target_include_directories(bvh_io PUBLIC ${MOCAP_ROOT})
target_link_libraries(bvh_io PUBLIC Eigen3::Eigen)
target_compile_options(bvh_io PUBLIC ${SANITIZERS} -fsanitize=fuzzer-no-link -Wall -Wextra)
target_link_options(bvh_io PUBLIC ${SANITIZERS})

foreach(reader c3d trc markers_csv bvh)
  add_executable(${reader}_reader_fuzz ${reader}_reader_fuzz.cc)
  target_link_libraries(${reader}_reader_fuzz PRIVATE marker_io bvh_io)
  target_link_options(${reader}_reader_fuzz PRIVATE -fsanitize=fuzzer)
endforeach()

# Writes the seed corpus (io/fuzz/corpus/*, checked in): build-fuzz/make_seeds io/fuzz/corpus
add_executable(make_seeds make_seeds.cc)
target_link_libraries(make_seeds PRIVATE marker_io)
