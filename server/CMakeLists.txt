# pace::server — the gRPC service: batching, robot connections, supervisor routing, auth, health.
add_library(pace_server
  src/config.cpp
)
add_library(pace::server ALIAS pace_server)
target_include_directories(pace_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pace_server PUBLIC pace::core pace::proto pace::models)
pace_warnings(pace_server)
