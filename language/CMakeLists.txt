# pace::language — rally pace notes and plain English to symbolic instructions (deterministic parser).
# Standard library and pace::core only.
add_library(pace_language
  src/interpreter.cpp
  src/lexicon.cpp
  src/parser.cpp
)
add_library(pace::language ALIAS pace_language)
target_include_directories(pace_language PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pace_language PUBLIC pace::core)
pace_warnings(pace_language)

# pace::language_llm — the optional language-model backend (OpenAI-compatible chat completions over plain
# HTTP). A separate target because it pulls cpp-httplib (and, through Debian's build of it, OpenSSL, zlib
# and brotli) and nlohmann_json.
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# The system prompt lives in prompts/ as plain text; it is compiled in as bytes so the binary does not
# depend on where the source tree is. Editing the prompt re-runs the configure step.
set(PACE_LANGUAGE_PROMPT ${CMAKE_CURRENT_SOURCE_DIR}/prompts/instructions_system.md)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PACE_LANGUAGE_PROMPT})
file(READ ${PACE_LANGUAGE_PROMPT} pace_prompt_hex HEX)
string(LENGTH "${pace_prompt_hex}" pace_prompt_hex_len)
math(EXPR pace_prompt_size "${pace_prompt_hex_len} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," pace_prompt_bytes "${pace_prompt_hex}")
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/instructions_system_prompt.cpp CONTENT
"// Generated from language/prompts/instructions_system.md by language/CMakeLists.txt. Do not edit.
#include <cstddef>
namespace pace::language {
extern const unsigned char kInstructionsSystemPrompt[] = {${pace_prompt_bytes} 0x00};
extern const size_t kInstructionsSystemPromptSize = ${pace_prompt_size};
}  // namespace pace::language
")

add_library(pace_language_llm
  src/llm_interpreter.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/generated/instructions_system_prompt.cpp
)
add_library(pace::language_llm ALIAS pace_language_llm)
target_link_libraries(pace_language_llm
  PUBLIC pace::language
  PRIVATE PkgConfig::CPP_HTTPLIB nlohmann_json::nlohmann_json Threads::Threads)
pace_warnings(pace_language_llm)
