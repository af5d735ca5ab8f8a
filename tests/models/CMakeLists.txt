find_package(nlohmann_json 3 REQUIRED)
pace_add_test(encoding_test SOURCES encoding_test.cpp LIBS pace::models nlohmann_json::nlohmann_json)

# The Python side of the same vectors (Debian's interpreter, which has numpy and torch).
add_test(NAME python.encoding
         COMMAND ${PACE_PYTHON} -m unittest -v tests.models.test_encoding
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(python.encoding PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_SOURCE_DIR}/models")
# The serving graph export traces equals the reference graph (fp32) and stays close in bf16.
add_test(NAME python.serving_graph
         COMMAND ${PACE_PYTHON} -m unittest -v tests.models.test_serving_graph
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(python.serving_graph PROPERTIES TIMEOUT 300)
# Forecaster v2 tooling: the mirror augmentation against a hand-made mirror, the subgoal losses, the
# soft-argmax-in-mode decoding and the spatial-softmax heatmap of the export.
add_test(NAME python.forecaster_v2
         COMMAND ${PACE_PYTHON} -m unittest -v tests.models.test_forecaster_v2
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(python.forecaster_v2 PROPERTIES TIMEOUT 300 ENVIRONMENT "PYTHONPATH=${CMAKE_SOURCE_DIR}/models")
# bench/models/wall_probe.py's IoU under a logit bias and with a one-cell tolerance, on one row by hand.
add_test(NAME python.wall_probe
         COMMAND ${PACE_PYTHON} -m unittest -v tests.models.test_wall_probe
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(python.wall_probe PROPERTIES TIMEOUT 120 ENVIRONMENT "PYTHONPATH=${CMAKE_SOURCE_DIR}/models")

if(PACE_BUILD_MODELS)
  # Export round trip: Python exports a random model with golden outputs, the C++ runtime must agree.
  add_test(NAME models.make_test_model
           COMMAND ${PACE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_test_model.py --out ${CMAKE_BINARY_DIR}/test_model)
  set_tests_properties(models.make_test_model PROPERTIES FIXTURES_SETUP test_model TIMEOUT 300)
  pace_add_test(runtime_test SOURCES runtime_test.cpp LIBS pace::models
                PROPERTIES FIXTURES_REQUIRED test_model)
endif()

if(TARGET pace-datagen AND NOT PACE_SANITIZE)
  # A real, tiny training run (Python; the sanitizer build has nothing of its own to check in it) on data the project's own generator makes (loss must fall; resume; export).
  add_test(NAME python.tiny_training
           COMMAND ${PACE_PYTHON} -m unittest -v tests.models.test_training
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(python.tiny_training PROPERTIES TIMEOUT 900 ENVIRONMENT
    "PACE_DATAGEN=$<TARGET_FILE:pace-datagen>;PACE_TEST_WORK=${CMAKE_CURRENT_BINARY_DIR}/tiny_training")
  # Forecaster v2 tooling end to end: every subgoal loss with mirroring, learning curves across a resume,
  # the plot, a spatial-ce export and both evaluation decodings.
  add_test(NAME python.training_v2
           COMMAND ${PACE_PYTHON} -m unittest -v tests.models.test_training_v2
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(python.training_v2 PROPERTIES TIMEOUT 900 ENVIRONMENT
    "PACE_DATAGEN=$<TARGET_FILE:pace-datagen>;PACE_TEST_WORK=${CMAKE_CURRENT_BINARY_DIR}/training_v2")
endif()
