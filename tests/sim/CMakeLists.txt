pace_add_test(geometry_test SOURCES geometry_test.cpp LIBS pace::sim)
pace_add_test(world_test SOURCES world_test.cpp LIBS pace::sim)
pace_add_test(visibility_test SOURCES visibility_test.cpp LIBS pace::sim)
pace_add_test(visibility_within_test SOURCES visibility_within_test.cpp LIBS pace::sim)
pace_add_test(lidar_test SOURCES lidar_test.cpp LIBS pace::sim)
pace_add_test(level2_test SOURCES level2_test.cpp LIBS pace::sim)
pace_add_test(link_distance_test SOURCES link_distance_test.cpp LIBS pace::sim)
pace_add_test(world_generator_test SOURCES world_generator_test.cpp LIBS pace::sim)
pace_add_test(path_test SOURCES path_test.cpp LIBS pace::sim)
pace_add_test(oracle_test SOURCES oracle_test.cpp LIBS pace::sim)
pace_add_test(ros_map_test SOURCES ros_map_test.cpp LIBS pace::sim)
pace_add_test(npy_test SOURCES npy_test.cpp LIBS pace::sim)
pace_add_test(dataset_test SOURCES dataset_test.cpp LIBS pace::sim)

# The command-line tool end to end: 12 tiny worlds, then the manifest is checked (flat link-diameter
# histogram, disjoint splits, shard files present with the recorded CRC-32), and a second run with a
# different thread count must give identical bytes. Under the sanitizers it takes about 110 s alone on 2
# cores and ran past 300 s beside other jobs: the limit leaves room for a loaded machine.
add_test(NAME sim_datagen_smoke
         COMMAND ${PACE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/datagen_smoke.py $<TARGET_FILE:pace-datagen>
                 ${CMAKE_CURRENT_BINARY_DIR}/datagen_smoke)
set_tests_properties(sim_datagen_smoke PROPERTIES TIMEOUT 600)
