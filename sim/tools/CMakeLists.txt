add_executable(pace-datagen datagen_main.cpp)
target_link_libraries(pace-datagen PRIVATE pace::sim CLI11::CLI11 spdlog::spdlog Threads::Threads)
pace_warnings(pace-datagen)

if(TARGET pace_sim_render)
  add_executable(pace-render render_main.cpp)
  target_link_libraries(pace-render PRIVATE pace::sim pace::sim_render CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)
  pace_warnings(pace-render)
endif()
