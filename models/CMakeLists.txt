# pace::models — the instruction encoding and the forecaster's C++ inference runtime (libtorch).
# Python training code lives in models/pace_models/ (run with Debian's /usr/bin/python3).
find_package(nlohmann_json 3 REQUIRED)

add_library(pace_models
  src/encoding.cpp
)
add_library(pace::models ALIAS pace_models)
target_include_directories(pace_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pace_models PUBLIC pace::core)
pace_warnings(pace_models)

if(PACE_BUILD_MODELS)
  target_sources(pace_models PRIVATE src/runtime.cpp)
  target_link_libraries(pace_models PUBLIC ${TORCH_LIBRARIES} PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(pace_models PUBLIC PACE_HAVE_TORCH=1)
endif()
