# pace-parse: text -> symbolic instructions on the command line; --json prints ParseInstructionResponse in
# protobuf's canonical JSON mapping. Lives in client/ because it includes generated protobuf headers.
find_package(nlohmann_json 3 REQUIRED)
add_executable(pace-parse pace_parse.cpp)
target_link_libraries(pace-parse PRIVATE pace::language pace::proto CLI11::CLI11 nlohmann_json::nlohmann_json)
pace_warnings(pace-parse)
