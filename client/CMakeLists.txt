# pace::client — the robot client library (connect, stream, plan locally) and the command-line tools.
# Never links torch.
add_library(pace_client
  src/channel.cpp
  src/config.cpp
  src/fleet_channel.cpp
  src/local_controller.cpp
  src/robot_client.cpp
)
add_library(pace::client ALIAS pace_client)
target_include_directories(pace_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pace_client PUBLIC pace::core pace::proto pace::planner gRPC::grpc++)
pace_warnings(pace_client)

add_subdirectory(apps)  # pace-robot, pace-oracle, pace-supervisor, pace-fleet-report
add_subdirectory(tools)  # pace-parse
add_subdirectory(console)  # pace-console, the supervisor console in the browser
