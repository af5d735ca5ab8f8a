# pace-eval-nav: the closed-loop navigation evaluation (paper Table I). The episode and report code is the
# library pace_nav_eval (pace::nav_eval) so the tests in tests/bench/ link it; the forecaster clients
# (in-process runtime, pace-server over gRPC) are compiled in when models and the service are built.
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(pace_nav_eval src/episode.cpp src/evaluation.cpp src/report.cpp)
add_library(pace::nav_eval ALIAS pace_nav_eval)
target_include_directories(pace_nav_eval PUBLIC include PRIVATE src)
target_link_libraries(pace_nav_eval PUBLIC pace::sim pace::planner
                      PRIVATE pace::sim_render nlohmann_json::nlohmann_json ${OpenCV_LIBS} Threads::Threads)
if(PACE_BUILD_MODELS AND PACE_BUILD_SERVICE)
  target_sources(pace_nav_eval PRIVATE src/forecast_sources.cpp)
  target_link_libraries(pace_nav_eval PRIVATE pace::models pace::server pace::proto)
  target_compile_definitions(pace_nav_eval PUBLIC PACE_NAV_WITH_FORECASTER=1)
endif()
pace_warnings(pace_nav_eval)

add_executable(pace-eval-nav pace_eval_nav.cpp)
target_link_libraries(pace-eval-nav PRIVATE pace::nav_eval CLI11::CLI11)
pace_warnings(pace-eval-nav)
