pace_add_test(server_config_test SOURCES config_test.cpp LIBS pace::server)

if(PACE_BUILD_MODELS)
  # These run a real pace-server on a loopback port the OS picks, with the model exported by the
  # models.make_test_model fixture (tests/models/), and talk to it with real gRPC clients.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(PACE_TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  pace_add_test(batcher_test SOURCES batcher_test.cpp LIBS pace::server
                PROPERTIES FIXTURES_REQUIRED test_model)
  find_package(nlohmann_json 3 REQUIRED)
  pace_add_test(server_test SOURCES server_test.cpp LIBS pace::server pace::proto PkgConfig::PACE_TEST_HTTPLIB
                nlohmann_json::nlohmann_json PROPERTIES FIXTURES_REQUIRED test_model)

  # A client in another language, written from the .proto alone: protoc's Python messages and a plain
  # grpcio channel (python3-grpcio), against a pace-server process.
  add_test(NAME python.grpc_client_smoke
           COMMAND ${PACE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python_client_smoke.py
                   --server $<TARGET_FILE:pace-server> --model ${CMAKE_BINARY_DIR}/test_model/model
                   --proto-dir ${CMAKE_SOURCE_DIR}/proto --work ${CMAKE_CURRENT_BINARY_DIR}/python_client)
  set_tests_properties(python.grpc_client_smoke PROPERTIES FIXTURES_REQUIRED test_model TIMEOUT 180)

  # A model that cannot be loaded stops pace-server with exit status 3 (missing directory, corrupt file).
  add_test(NAME server.model_fault_smoke
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/model_fault_smoke.sh $<TARGET_FILE:pace-server>
                   ${CMAKE_BINARY_DIR}/test_model/model ${CMAKE_CURRENT_BINARY_DIR}/model_fault_smoke)
  set_tests_properties(server.model_fault_smoke PROPERTIES FIXTURES_REQUIRED test_model TIMEOUT 300)

  # pace-load's two modes (Forecaster callers, Fleet robots) against a real pace-server.
  add_test(NAME bench.pace_load_smoke
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pace_load_smoke.sh $<TARGET_FILE:pace-server> $<TARGET_FILE:pace-load>
                   ${CMAKE_BINARY_DIR}/test_model/model ${CMAKE_CURRENT_BINARY_DIR}/pace_load_smoke)
  set_tests_properties(bench.pace_load_smoke PROPERTIES FIXTURES_REQUIRED test_model TIMEOUT 120)
endif()

# Fleet (server/README.md, "Fleet").
pace_add_test(fleet_instructions_test SOURCES fleet_instructions_test.cpp LIBS pace::server)
# The fleet core, hub and write queue without gRPC or a model; the stores (SQLite, Redis) on their own.
pace_add_test(fleet_core_test SOURCES fleet_core_test.cpp LIBS pace::fleet)
pace_add_test(write_queue_test SOURCES write_queue_test.cpp LIBS pace::fleet)
# The auth table is server-internal (server/src/auth.h).
pace_add_test(auth_test SOURCES auth_test.cpp LIBS pace::server)
target_include_directories(auth_test PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
# The store tests start their own redis-server; without one they fail and say so (never skip).
find_package(SQLite3 REQUIRED)
find_program(PACE_REDIS_SERVER redis-server)
if(NOT PACE_REDIS_SERVER)
  message(WARNING "redis-server not found: the Redis store tests will fail (scripts/setup-deps.sh installs it)")
  set(PACE_REDIS_SERVER "")
endif()
pace_add_test(fleet_store_test SOURCES fleet_store_test.cpp LIBS pace::server SQLite::SQLite3)
target_compile_definitions(fleet_store_test PRIVATE PACE_REDIS_SERVER="${PACE_REDIS_SERVER}")
if(PACE_BUILD_MODELS)
  pace_add_test(fleet_service_test SOURCES fleet_service_test.cpp LIBS pace::server pace::proto SQLite::SQLite3
                PROPERTIES FIXTURES_REQUIRED test_model)
  target_compile_definitions(fleet_service_test PRIVATE PACE_REDIS_SERVER="${PACE_REDIS_SERVER}")
  # pace-server SIGKILLed during delivery and a batch, restarted on the same database.
  pace_add_test(server_kill_test SOURCES server_kill_test.cpp LIBS pace::server pace::proto
                PROPERTIES FIXTURES_REQUIRED test_model TIMEOUT 300)
  target_compile_definitions(server_kill_test PRIVATE PACE_SERVER_BIN="$<TARGET_FILE:pace-server>"
                                                      PACE_REDIS_SERVER="${PACE_REDIS_SERVER}")
  add_dependencies(server_kill_test pace-server)
  # Hostile clients (server/README.md, "Hostile clients"); prints the good robot's forecast p50/p99.
  pace_add_test(hostile_client_test SOURCES hostile_client_test.cpp LIBS pace::server pace::proto
                PROPERTIES FIXTURES_REQUIRED test_model TIMEOUT 300)
endif()
