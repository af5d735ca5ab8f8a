find_package(nlohmann_json 3 REQUIRED)
pace_add_test(encoding_test SOURCES encoding_test.cpp LIBS pace::models nlohmann_json::nlohmann_json)

# The Python side of the same vectors (Debian's interpreter, which has numpy and torch).
add_test(NAME python.encoding
         COMMAND ${PACE_PYTHON} -m unittest -v tests.models.test_encoding
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(python.encoding PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_SOURCE_DIR}/models")
