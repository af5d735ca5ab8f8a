# libFuzzer over every decoder that takes outside bytes (tests/fuzz/README.md): the pace.v1 requests
# through the server's conversions and checks, the ROS map reader, the pace.world reader, the auth file and
# pace-server's config file. Each target runs for a bounded 15 s (clang only; skipped where clang++ is
# missing, and in the sanitizer build, since the fuzzer binaries carry ASan and UBSan themselves). The
# targets share one build folder, so they run one after another (RESOURCE_LOCK).
find_program(PACE_CLANGXX NAMES clang++ clang++-14)
if(PACE_CLANGXX AND NOT PACE_SANITIZE)
  set(pace_fuzz_targets ros_map world)
  if(PACE_BUILD_SERVICE)
    list(APPEND pace_fuzz_targets forecast_request language_request fleet auth_file server_config)
  endif()
  foreach(target IN LISTS pace_fuzz_targets)
    add_test(NAME fuzz.${target}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${target} ${CMAKE_CURRENT_BINARY_DIR}/out 15)
    set_tests_properties(fuzz.${target} PROPERTIES ENVIRONMENT "CLANGXX=${PACE_CLANGXX}" LABELS fuzz
                         TIMEOUT 600 RESOURCE_LOCK pace_fuzz_build)
  endforeach()
endif()
