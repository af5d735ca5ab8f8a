// tests/support/instructions.h — a symbolic instruction from its parts, for the tests that build notes by
// hand.
#pragma once

#include "pace/core/instruction.h"

namespace pace::testing {

// A turn `meters` ahead, with the distance bin that distance falls in.
inline Instruction Turn(Direction d, int severity, double meters) {
  Instruction in;
  in.direction = d;
  in.severity = severity;
  in.distance_m = meters;
  in.distance = DistanceBinFromMeters(meters);
  return in;
}

}  // namespace pace::testing
