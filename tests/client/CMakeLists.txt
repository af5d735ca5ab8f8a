pace_add_test(client_config_test SOURCES config_test.cpp LIBS pace::client)

if(PACE_BUILD_MODELS)
  # A real pace-server (test model) in the test process; the client library itself never links torch.
  pace_add_test(robot_client_test SOURCES robot_client_test.cpp LIBS pace::client pace::server
                PROPERTIES FIXTURES_REQUIRED test_model)
endif()

if(PACE_BUILD_MODELS)
  # TLS and mutual TLS with throwaway certificates that the test makes with make_test_certs.sh (openssl).
  pace_add_test(tls_test SOURCES tls_test.cpp LIBS pace::client pace::server pace::proto
                PROPERTIES FIXTURES_REQUIRED test_model)
endif()
