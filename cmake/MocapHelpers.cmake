# One-line helpers so that every folder's CMakeLists.txt reads as a list of targets.
#
#   mocap_add_library(NAME SRCS a.cc b.cc DEPS other_lib Eigen3::Eigen)
#     -> static library target mocap_<NAME>; includes are rooted at the repo ("sim/twin.h").
#   mocap_add_test(NAME SRCS a_test.cc DEPS mocap_<lib> [LABELS e2e] [TIMEOUT s])
#     -> gtest executable <NAME>, each TEST registered with ctest (label "unit" by default).

set(MOCAP_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wno-missing-field-initializers)
# -pthread on every target and on the precompiled headers: some dependencies' flags (Aravis's
# glib, MPI) add it, it defines _REENTRANT, and a header precompiled without it is skipped, with
# a warning, by every target built with it.
set(MOCAP_COMMON_FLAGS ${MOCAP_WARNINGS} -pthread)

# Precompiled headers: every translation unit parsed Eigen and the standard library again (and
# every test GoogleTest), about 3.5 s (5 s) of each one's compile time on these machines. One
# precompiled header for the libraries and programs, one for the tests, each built once and
# reused by every target (the targets' flags are the same); a TU gets them whether or not it
# includes them, so a missing include shows only with -DMOCAP_PCH=OFF.
option(MOCAP_PCH "Precompile Eigen, the standard library and GoogleTest once for all targets" ON)
set(MOCAP_PCH_HEADERS <algorithm> <chrono> <cmath> <cstdint> <cstdio> <cstring> <filesystem> <fstream>
    <map> <memory> <optional> <random> <sstream> <string> <vector> <Eigen/Core> <Eigen/Geometry>)

# Makes the two precompiled-header targets (after Eigen and GoogleTest are found).
function(mocap_add_precompiled_headers)
  if(NOT MOCAP_PCH)
    return()
  endif()
  set(empty ${PROJECT_BINARY_DIR}/mocap_pch_empty.cc)
  if(NOT EXISTS ${empty})
    file(WRITE ${empty} "// The precompiled headers' own translation unit.\n")
  endif()
  add_library(mocap_pch_lib OBJECT ${empty})
  add_library(mocap_pch_test OBJECT ${empty})
  foreach(pch mocap_pch_lib mocap_pch_test)
    target_compile_features(${pch} PUBLIC cxx_std_20)
    target_compile_options(${pch} PRIVATE ${MOCAP_COMMON_FLAGS})
    target_link_libraries(${pch} PRIVATE Eigen3::Eigen)
  endforeach()
  target_link_libraries(mocap_pch_test PRIVATE GTest::gtest)
  target_precompile_headers(mocap_pch_lib PRIVATE ${MOCAP_PCH_HEADERS})
  target_precompile_headers(mocap_pch_test PRIVATE ${MOCAP_PCH_HEADERS} <gtest/gtest.h>)
endfunction()

# KIND: lib (default) or test: which precompiled header the target reuses.
function(mocap_target_defaults target)
  cmake_parse_arguments(ARG "" "KIND" "" ${ARGN})
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_compile_options(${target} PRIVATE ${MOCAP_COMMON_FLAGS})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
  if(MOCAP_PCH)
    if(ARG_KIND STREQUAL "test")
      target_precompile_headers(${target} REUSE_FROM mocap_pch_test)
    else()
      target_precompile_headers(${target} REUSE_FROM mocap_pch_lib)
    endif()
  endif()
endfunction()

function(mocap_add_library name)
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  set(target mocap_${name})
  add_library(${target} STATIC ${ARG_SRCS})
  mocap_target_defaults(${target})
  target_link_libraries(${target} PUBLIC ${ARG_DEPS})
endfunction()

# ONE_PROCESS: run the whole binary as one ctest test, for suites whose tests share an
# expensive fixture (a filmed session) that one process makes once.
function(mocap_add_test name)
  cmake_parse_arguments(ARG "ONE_PROCESS" "TIMEOUT" "SRCS;DEPS;LABELS" ${ARGN})
  set(target ${name})
  add_executable(${target} ${ARG_SRCS})
  mocap_target_defaults(${target} KIND test)
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if("unit" IN_LIST ARG_LABELS)
    set_property(GLOBAL APPEND PROPERTY MOCAP_UNIT_TESTS ${target})
  endif()
  if(ARG_ONE_PROCESS)
    add_test(NAME ${target} COMMAND ${target} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    # COST: these are the long ones; ctest starts them first so that the short ones fill in
    # around them (a fresh clone has no timing history to order by).
    set_tests_properties(${target} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT} COST 1000
      ENVIRONMENT "MOCAP_ROOT=${PROJECT_SOURCE_DIR};MOCAP_BIN=${PROJECT_BINARY_DIR}/bin")
    return()
  endif()
  gtest_discover_tests(${target}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
               ENVIRONMENT "MOCAP_ROOT=${PROJECT_SOURCE_DIR};MOCAP_BIN=${PROJECT_BINARY_DIR}/bin"
    DISCOVERY_TIMEOUT 60)
endfunction()
