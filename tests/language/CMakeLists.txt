pace_add_test(corpus_test SOURCES corpus_test.cpp LIBS pace::language)
target_compile_definitions(corpus_test PRIVATE PACE_LANGUAGE_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/corpus.tsv")
pace_add_test(parser_test SOURCES parser_test.cpp LIBS pace::language Threads::Threads)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# Talks to a chat-completions server the test itself starts on 127.0.0.1 (httplib::Server in a thread).
pace_add_test(llm_interpreter_test SOURCES llm_interpreter_test.cpp
              LIBS pace::language_llm PkgConfig::CPP_HTTPLIB nlohmann_json::nlohmann_json Threads::Threads)

# libFuzzer over the parser for a bounded 20 s (clang only; skipped where clang++ is missing, and in the
# sanitizer build, since the fuzzer binary carries ASan and UBSan itself).
find_program(PACE_CLANGXX NAMES clang++ clang++-14)
if(PACE_CLANGXX AND NOT PACE_SANITIZE)
  add_test(NAME language_fuzz COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${CMAKE_CURRENT_BINARY_DIR}/fuzz 20)
  set_tests_properties(language_fuzz PROPERTIES ENVIRONMENT "CLANGXX=${PACE_CLANGXX}" LABELS fuzz TIMEOUT 300)
endif()
