# One folder per module, one executable per unit (tests/<module>/<unit>_test.cpp), gtest_discover_tests.
# pace_add_test(<unit>_test SOURCES ... LIBS ... [PROPERTIES <ctest properties>...])
function(pace_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  pace_warnings(${name})
  # Where tests find source data (e.g. models/encoding_vectors.json) and fixtures written at test time.
  target_compile_definitions(${name} PRIVATE PACE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             PACE_BINARY_DIR="${CMAKE_BINARY_DIR}")
  # Discovery at test time so a sanitizer build does not run binaries during the build.
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "PACE_SOURCE_DIR=${CMAKE_SOURCE_DIR}" ${ARG_PROPERTIES})
endfunction()

add_subdirectory(core)
# Each module's tests live beside the others; a module folder is picked up when it has a CMakeLists.txt.
foreach(module sim planner language models proto server client bench layout)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND NOT module IN_LIST PACE_EXCLUDE_MODULES)
    if(module STREQUAL "proto" OR module STREQUAL "server" OR module STREQUAL "client")
      if(NOT PACE_BUILD_SERVICE)
        continue()
      endif()
    endif()
    add_subdirectory(${module})
  endif()
endforeach()
