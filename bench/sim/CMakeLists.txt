add_executable(pace_sim_bench sim_bench.cpp)
target_link_libraries(pace_sim_bench PRIVATE pace::sim benchmark::benchmark)
pace_warnings(pace_sim_bench)
# The large-map cases share their grid map with the sim tests.
target_include_directories(pace_sim_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
