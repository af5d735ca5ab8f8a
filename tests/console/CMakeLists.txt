# pace-console (client/console/README.md): its HTTP API in-process against a real pace-server, and the page in a
# real browser (headless Chromium driven by puppeteer-core) against pace-server with simulated robots.
if(TARGET pace_console AND PACE_BUILD_MODELS)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(PACE_CONSOLE_TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  find_package(nlohmann_json 3 REQUIRED)
  pace_add_test(console_test SOURCES console_test.cpp
                LIBS pace::console pace::server PkgConfig::PACE_CONSOLE_TEST_HTTPLIB nlohmann_json::nlohmann_json
                PROPERTIES FIXTURES_REQUIRED test_model)
endif()

if(TARGET pace-console AND TARGET pace-server AND TARGET pace-robot AND TARGET pace-supervisor)
  # Needs chromium and node (scripts/setup-deps.sh installs both and runs `npm ci` here for puppeteer-core);
  # the script says which is missing. Label "browser": `ctest -LE browser` leaves it out.
  add_test(NAME console.browser_test
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.sh $<TARGET_FILE:pace-server> $<TARGET_FILE:pace-robot>
                   $<TARGET_FILE:pace-console> $<TARGET_FILE:pace-supervisor> ${CMAKE_BINARY_DIR}/test_model/model
                   ${CMAKE_CURRENT_BINARY_DIR}/browser_test)
  set_tests_properties(console.browser_test PROPERTIES FIXTURES_REQUIRED test_model TIMEOUT 120 LABELS browser)
endif()
