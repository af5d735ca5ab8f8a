# pace::server — the gRPC service: batching, robot connections, supervisor routing, auth, health.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PACE_SERVER_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# The Redis fleet store's client (Debian's libhiredis-dev; scripts/setup-deps.sh installs it).
pkg_check_modules(PACE_SERVER_HIREDIS REQUIRED IMPORTED_TARGET hiredis)

# The fleet without a transport (server/README.md, "Fleet"): registry, instruction ledger and life cycle,
# the store interface, the hub that runs effects, the streams' write queue. No gRPC, protobuf or torch
# (cmake/layout_rules.cmake), so its tests need neither a model nor a server.
add_library(pace_fleet
  src/fleet_core.cpp
  src/fleet_hub.cpp
  src/fleet_instructions.cpp
)
add_library(pace::fleet ALIAS pace_fleet)
target_include_directories(pace_fleet PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pace_fleet PUBLIC pace::core PRIVATE spdlog::spdlog)
pace_warnings(pace_fleet)

add_library(pace_server
  src/batcher.cpp
  src/config.cpp
  src/metrics.cpp
  src/server.cpp
  # Fleet over gRPC: robot streams, supervisor RPCs, the SQLite and Redis stores, auth, TLS
  src/auth.cpp
  src/fleet_service.cpp
  src/note_codec.cpp
  src/redis_fleet_store.cpp
  src/sqlite_fleet_store.cpp
  src/tls.cpp
)
add_library(pace::server ALIAS pace_server)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenSSL REQUIRED)  # SHA-256 of bearer tokens (src/auth.cpp)
target_include_directories(pace_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pace_server
  PUBLIC pace::core pace::fleet pace::proto pace::models pace::language pace::language_llm
  PRIVATE gRPC::grpc++_reflection spdlog::spdlog PkgConfig::PACE_SERVER_HTTPLIB SQLite::SQLite3
          PkgConfig::PACE_SERVER_HIREDIS OpenSSL::Crypto
          nlohmann_json::nlohmann_json)
pace_warnings(pace_server)

add_executable(pace-server tools/pace_server_main.cpp)
target_link_libraries(pace-server PRIVATE pace::server CLI11::CLI11 spdlog::spdlog)
# The shipped model in this source tree is the default; PACE_MODEL_DIR or --model override it.
target_compile_definitions(pace-server PRIVATE PACE_DEFAULT_MODEL_DIR="${CMAKE_SOURCE_DIR}/models/weights/compact")
pace_warnings(pace-server)
