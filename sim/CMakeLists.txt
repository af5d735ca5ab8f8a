# pace::sim — worlds, simulated LiDAR, Level-1 / Level-2 ground truth, paths, the oracle and the dataset
# writer. Standard C++17, Eigen, nlohmann_json and pace::core only, so it builds on a bare training box.
find_package(nlohmann_json 3 REQUIRED)

add_library(pace_sim
  src/geometry.cpp
  src/world.cpp
  src/visibility.cpp
  src/local_world.cpp
  src/raster.cpp
  src/lidar.cpp
  src/level2.cpp
  src/link_distance.cpp
  src/world_generator.cpp
  src/path.cpp
  src/oracle.cpp
  src/ros_map.cpp
  src/npy.cpp
  src/dataset.cpp
)
add_library(pace::sim ALIAS pace_sim)
target_include_directories(pace_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(pace_sim PUBLIC pace::core Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
pace_warnings(pace_sim)

# The PNG renderer is the only part that needs OpenCV; it is optional so a bare box still builds pace_sim.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
if(OpenCV_FOUND)
  add_library(pace_sim_render src/render.cpp)
  add_library(pace::sim_render ALIAS pace_sim_render)
  target_include_directories(pace_sim_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_include_directories(pace_sim_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(pace_sim_render PUBLIC pace::sim PRIVATE ${OpenCV_LIBS})
  pace_warnings(pace_sim_render)
else()
  message(STATUS "OpenCV not found: pace_sim_render and pace-render are not built")
endif()

add_subdirectory(tools)
