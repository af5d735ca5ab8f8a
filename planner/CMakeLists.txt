# pace::planner — Log-MPPI local planner: motion models (differential drive, Ackermann), robot presets, normal-log-normal noise, inflated costmap,
# batch cost terms, Savitzky-Golay smoothing, optional thread pool. Eigen and pace::core only.
add_library(pace_planner
  src/cost_terms.cpp
  src/costmap.cpp
  src/goal_field.cpp
  src/kinematic_sim.cpp
  src/log_mppi.cpp
  src/noise.cpp
  src/savitzky_golay.cpp
  src/thread_pool.cpp
  src/motion_model.cpp
  src/plant.cpp
  src/presets.cpp
  src/recovery.cpp
)
add_library(pace::planner ALIAS pace_planner)
target_include_directories(pace_planner
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(pace_planner PUBLIC pace::core Eigen3::Eigen PRIVATE Threads::Threads)
pace_warnings(pace_planner)
# The planner never reads errno; without this, every sqrt keeps a branch to the libm call for negative
# arguments and the batch loops (noise, rollouts, goal distances) cannot vectorise.
target_compile_options(pace_planner PRIVATE -fno-math-errno)
# The files with AVX2 clones of their batch loops (src/internal/batch_clones.h): no fused multiply-add
# contraction, so a clone computes the same bits as the baseline code. (noise.cpp's clone keeps its FMA: the
# noise it draws on CPUs with AVX2 is what every recorded run used.)
set_source_files_properties(src/cost_terms.cpp src/goal_field.cpp src/motion_model.cpp
  PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
