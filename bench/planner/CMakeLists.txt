add_executable(pace_planner_bench planner_bench.cpp)
target_link_libraries(pace_planner_bench PRIVATE pace::planner benchmark::benchmark)
pace_warnings(pace_planner_bench)
