pace_add_test(server_config_test SOURCES config_test.cpp LIBS pace::server)
