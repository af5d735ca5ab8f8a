# Benchmarks (Google Benchmark) and bench tools. Each module's benchmarks live in bench/<module>/.
foreach(module core sim planner language models server nav)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND NOT module IN_LIST PACE_EXCLUDE_MODULES)
    if(module STREQUAL "server" AND NOT PACE_BUILD_SERVICE)
      continue()
    endif()
    add_subdirectory(${module})
  endif()
endforeach()
