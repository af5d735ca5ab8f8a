// tests/fuzz/fuzz_proto_support.h — what the pace.v1 message targets share beyond fuzz_support.h (which the
// targets without protobuf include alone).
#pragma once

#include <google/protobuf/stubs/logging.h>

#include <cstdlib>

#include "fuzz_support.h"

namespace pace::fuzz {

// LLVMFuzzerInitialize of a message target: silences protobuf's log (invalid UTF-8 in a string field is
// logged, then refused), and with PACE_FUZZ_MAKE_SEEDS set writes the seeds and exits.
inline int InitializeMessageTarget(void (*write_seeds)()) {
  google::protobuf::SetLogHandler(nullptr);
  if (MakingSeeds() != nullptr) {
    write_seeds();
    std::exit(0);
  }
  return 0;
}

}  // namespace pace::fuzz
