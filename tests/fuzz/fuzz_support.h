// fuzz_support.h — what the decoder fuzz targets of tests/fuzz/ share: seed files, scratch files for
// readers that take a path, and the one failure rule.
//
// A target aborts (libFuzzer records the input) when a decoder breaks its contract: an unexpected status
// code, a value that passed one check and fails the next, or a round trip that does not come back.
//
//   extern "C" int LLVMFuzzerInitialize(int*, char***) {
//     if (pace::fuzz::MakingSeeds()) { pace::fuzz::WriteSeed("blank", bytes); std::exit(0); }
//     return 0;
//   }
//   const std::string path = pace::fuzz::WriteScratch("auth.json", data, size);
//
// Threading: single-threaded, as libFuzzer calls targets.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <utility>

#include "pace/core/status.h"

namespace pace::fuzz {

// Prints why and aborts, so that libFuzzer keeps the input as a crash.
[[noreturn]] inline void Fail(const std::string& why) {
  std::fprintf(stderr, "fuzz target contract broken: %s\n", why.c_str());
  std::abort();
}

// Decoders answer bad input with INVALID_ARGUMENT (or `also`, e.g. NOT_FOUND for a file the input names).
inline void ExpectRejected(const Status& s, const char* what,
                           StatusCode also = StatusCode::kInvalidArgument) {
  if (s.ok()) Fail(std::string(what) + ": expected an error");
  if (s.code() != StatusCode::kInvalidArgument && s.code() != also) {
    Fail(std::string(what) + ": unexpected code: " + s.ToString());
  }
  if (s.message().empty()) Fail(std::string(what) + ": error without a message");
}

// Set (to a folder) when run_fuzz.sh asks the target to write its generated seeds and exit.
inline const char* MakingSeeds() { return std::getenv("PACE_FUZZ_MAKE_SEEDS"); }

inline void WriteSeed(const std::string& name, const std::string& bytes) {
  std::ofstream out(std::string(MakingSeeds()) + "/" + name, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// A folder of this process's own for the readers that take a path (removed at exit).
inline const std::string& ScratchDir() {
  // Never destroyed: the exit handler that removes the folder runs after static destructors.
  static const std::string* dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/pace-fuzz-XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) Fail("cannot create a scratch folder");
    auto* kept = new std::string(pattern);
    std::atexit([] {
      std::error_code ignored;
      std::filesystem::remove_all(*dir, ignored);
    });
    return kept;
  }();
  return *dir;
}

// Writes the bytes to ScratchDir()/name and returns the path.
inline std::string WriteScratch(const std::string& name, std::string_view bytes) {
  const std::string path = ScratchDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) Fail("cannot write " + path);
  return path;
}

// Splits at the first `separator`: (before, after); without one, (all, "").
inline std::pair<std::string_view, std::string_view> SplitAt(std::string_view all,
                                                             std::string_view separator) {
  const size_t at = all.find(separator);
  if (at == std::string_view::npos) return {all, {}};
  return {all.substr(0, at), all.substr(at + separator.size())};
}

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return std::string_view(reinterpret_cast<const char*>(data), size);
}

}  // namespace pace::fuzz
