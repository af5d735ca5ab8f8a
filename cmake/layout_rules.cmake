# The layout's dependency rules (README.md, "Layout"), applied to this build's targets once they all exist.
# A rule broken by any link, static or shared, direct or transitive, stops the configure step.
include(${CMAKE_CURRENT_LIST_DIR}/dependency_rules.cmake)

# torch and its libraries, by target name or file name.
set(_pace_torch "^torch|^c10|libtorch|libc10|^caffe2")
set(_pace_rpc "^gRPC::|^protobuf::|libgrpc|libprotobuf|^pace_proto|^pace::proto")

foreach(t pace_core pace_sim pace_planner pace-datagen)
  pace_forbid_dependencies(TARGET ${t} FORBID "${_pace_rpc}" "${_pace_torch}" "^pace_server|^pace::server"
                           "^pace_client|^pace::client"
                           REASON "core/, sim/ and planner/ build with the standard library and Eigen alone")
endforeach()
foreach(t pace_client pace-robot pace-oracle pace-supervisor pace-parse pace-fleet-report pace_console pace-console)
  pace_forbid_dependencies(TARGET ${t} FORBID "${_pace_torch}" "^pace_models$|^pace::models$" "^pace_server|^pace::server"
                           REASON "the robot-side client and its tools never link the models or the server")
endforeach()
pace_forbid_dependencies(TARGET pace-supervisor FORBID "^pace_sim|^pace::sim"
                         REASON "pace-supervisor is a pure Fleet client; the simulation co-driver is pace-oracle")
foreach(t pace_console pace-console)
  pace_forbid_dependencies(TARGET ${t} FORBID "^pace_sim|^pace::sim" "^pace_language|^pace::language"
                           REASON "pace-console is a pure supervisor client: parsing and fleet state are the server's")
endforeach()
foreach(t pace_fleet fleet_core_test write_queue_test)
  pace_forbid_dependencies(TARGET ${t} FORBID "${_pace_rpc}" "${_pace_torch}" "^pace_models$|^pace::models$"
                           "^pace_server$|^pace::server$"
                           REASON "the fleet core is state and rules without a transport: no gRPC, protobuf or torch")
endforeach()
