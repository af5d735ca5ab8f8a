pace_add_test(client_config_test SOURCES config_test.cpp LIBS pace::client)
