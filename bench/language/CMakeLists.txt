add_executable(language_benchmark parse_benchmark.cpp)
target_link_libraries(language_benchmark PRIVATE pace::language benchmark::benchmark)
pace_warnings(language_benchmark)
