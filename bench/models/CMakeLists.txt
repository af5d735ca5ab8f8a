if(PACE_BUILD_MODELS)
  find_package(nlohmann_json 3 REQUIRED)
  add_executable(pace_models_bench models_bench.cpp)
  target_link_libraries(pace_models_bench PRIVATE pace::models nlohmann_json::nlohmann_json
                        benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(pace_models_bench PRIVATE
    PACE_DEFAULT_MODEL_DIR="${CMAKE_SOURCE_DIR}/models/weights/compact")
  pace_warnings(pace_models_bench)
endif()
