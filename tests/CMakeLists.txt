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

# Each module's tests live in tests/<module>/; proto/, server/ and client/ are built with the service only.
foreach(module IN LISTS PACE_LIBRARY_MODULES)
  add_subdirectory(${module})
endforeach()
if(PACE_BUILD_SERVICE)
  add_subdirectory(proto)
  if(TARGET pace_server)
    add_subdirectory(server)
  endif()
  add_subdirectory(client)
  add_subdirectory(console)
endif()
add_subdirectory(bench)
add_subdirectory(fuzz)
add_subdirectory(layout)
