# pace::models — the instruction encoding and the forecaster's C++ inference runtime.
# Python training code lives in models/pace_models/ (run with Debian's /usr/bin/python3).
add_library(pace_models
  src/encoding.cpp
)
add_library(pace::models ALIAS pace_models)
target_include_directories(pace_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pace_models PUBLIC pace::core)
pace_warnings(pace_models)
