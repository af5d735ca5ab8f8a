add_executable(pace_sim_bench sim_bench.cpp)
target_link_libraries(pace_sim_bench PRIVATE pace::sim benchmark::benchmark)
pace_warnings(pace_sim_bench)
