pace_add_test(convert_test SOURCES convert_test.cpp LIBS pace::proto)
