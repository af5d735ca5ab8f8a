pace_add_test(motion_model_test SOURCES motion_model_test.cpp LIBS pace::planner)
pace_add_test(costmap_test SOURCES costmap_test.cpp LIBS pace::planner)
pace_add_test(noise_test SOURCES noise_test.cpp LIBS pace::planner)
pace_add_test(savitzky_golay_test SOURCES savitzky_golay_test.cpp LIBS pace::planner)
pace_add_test(goal_field_test SOURCES goal_field_test.cpp LIBS pace::planner)
pace_add_test(cost_terms_test SOURCES cost_terms_test.cpp LIBS pace::planner)
pace_add_test(log_mppi_test SOURCES log_mppi_test.cpp LIBS pace::planner)
pace_add_test(closed_loop_test SOURCES closed_loop_test.cpp LIBS pace::planner)
pace_add_test(recovery_test SOURCES recovery_test.cpp LIBS pace::planner)
# Replaces the global operator new/delete with counting versions: its own executable.
pace_add_test(allocation_test SOURCES allocation_test.cpp LIBS pace::planner)
# The vectorisable float kernels are private to the library; their test reaches into planner/src.
pace_add_test(fast_math_test SOURCES fast_math_test.cpp LIBS pace::planner)
target_include_directories(fast_math_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../planner/src)
