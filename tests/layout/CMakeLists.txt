# Layout rules that the build must keep. The dependency rules (cmake/layout_rules.cmake) run at configure
# time on the link graph, so a broken rule stops the configure step; these tests show the check catches a
# forbidden link three targets away (through an alias and $<LINK_ONLY:...>) and passes a clean graph.
add_test(NAME layout.dependency_rule_catches_a_violation
         COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/rule_selftest
                 -B ${CMAKE_CURRENT_BINARY_DIR}/rule_selftest_bad)
set_tests_properties(layout.dependency_rule_catches_a_violation PROPERTIES
  PASS_REGULAR_EXPRESSION "dependency rule broken: app reaches forbidden_lib \\(via app -> ns::middle ->")
add_test(NAME layout.dependency_rule_passes_a_clean_graph
         COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/rule_selftest
                 -B ${CMAKE_CURRENT_BINARY_DIR}/rule_selftest_clean -DPACE_SELFTEST_CLEAN=ON)

# The format rule (.clang-format at the top): every tracked C++ file is clang-format clean.
add_test(NAME layout.format COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR})

# The machine-path rule: no tracked file records an absolute path of the machine that wrote it.
add_test(NAME layout.machine_paths COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_machine_paths.sh ${PROJECT_SOURCE_DIR})

# The README flag rule: every --flag that a README (or docs/*.md) names on a command line of a project
# binary is one the binary's --help names (check_readme_flags.py; it runs --help only, nothing slow). bench/
# is added after tests/, so the test is registered at the end of the top-level directory, once every target
# exists, and only in a configuration that builds the service and the bench tools the READMEs call.
function(pace_add_readme_flags_test)
  if(TARGET pace-server AND TARGET pace-robot AND TARGET pace-datagen AND TARGET pace-eval-nav)
    add_test(NAME layout.readme_flags
             COMMAND ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/check_readme_flags.sh ${PROJECT_SOURCE_DIR}
                     ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PACE_PYTHON})
    set_tests_properties(layout.readme_flags PROPERTIES TIMEOUT 300)
  endif()
  # The deploy rule (check_deploy.py): deploy/'s flags, ports, probes and environment agree with the
  # binaries, and the image's runtime packages install on Debian 12 (apt-get --simulate).
  if(TARGET pace-server AND TARGET pace-robot AND TARGET pace-oracle)
    add_test(NAME layout.deploy COMMAND ${PACE_PYTHON} ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/check_deploy.py
                                        ${PROJECT_SOURCE_DIR} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
    set_tests_properties(layout.deploy PROPERTIES TIMEOUT 300)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL pace_add_readme_flags_test)
