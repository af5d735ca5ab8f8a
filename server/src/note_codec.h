// note_codec.h (server-internal) — a note's instructions as bytes, the same in every fleet store: a
// serialized pace.v1.InstructionList (the SQLite column `instructions`, the Redis hash field).
//
//   std::string bytes = EncodeInstructions(note.instructions);
//   StatusOr<std::vector<Instruction>> back = DecodeInstructions(bytes);   // DATA_LOSS when corrupt
//
// Threading: pure functions.
#pragma once

#include <string>
#include <vector>

#include "pace/core/instruction.h"
#include "pace/core/status.h"

namespace pace::server {

std::string EncodeInstructions(const std::vector<Instruction>& instructions);
StatusOr<std::vector<Instruction>> DecodeInstructions(const std::string& bytes);

}  // namespace pace::server
