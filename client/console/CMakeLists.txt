# pace::console — pace-console, the supervisor console in the browser: an HTTP server (cpp-httplib) that is a
# supervisor client of the Fleet service and serves the page in web/, compiled in. Holds no fleet state;
# links the client library, never the simulator, the models or the server.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PACE_CONSOLE_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json 3 REQUIRED)

set(PACE_CONSOLE_WEB index.html console.js console.css)
set(PACE_CONSOLE_WEB_PATHS ${PACE_CONSOLE_WEB})
list(TRANSFORM PACE_CONSOLE_WEB_PATHS PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/web/)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/console_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/console_assets.cpp
          -DWEB_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web "-DFILES=${PACE_CONSOLE_WEB}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${PACE_CONSOLE_WEB_PATHS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the console page" VERBATIM)

add_library(pace_console src/console.cpp ${CMAKE_CURRENT_BINARY_DIR}/console_assets.cpp)
add_library(pace::console ALIAS pace_console)
target_include_directories(pace_console PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(pace_console PUBLIC pace::client PRIVATE PkgConfig::PACE_CONSOLE_HTTPLIB
                      nlohmann_json::nlohmann_json spdlog::spdlog)
pace_warnings(pace_console)

add_executable(pace-console pace_console.cpp)
target_link_libraries(pace-console PRIVATE pace::console CLI11::CLI11 spdlog::spdlog)
pace_warnings(pace-console)
