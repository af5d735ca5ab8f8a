#include "note_codec.h"

#include "pace/proto/convert.h"
#include "pace/v1/fleet.pb.h"

namespace pace::server {

std::string EncodeInstructions(const std::vector<Instruction>& ins) {
  v1::InstructionList list;
  for (const Instruction& in : ins) proto::InstructionToProto(in, list.add_instructions());
  return list.SerializeAsString();
}

StatusOr<std::vector<Instruction>> DecodeInstructions(const std::string& bytes) {
  v1::InstructionList list;
  if (!list.ParseFromString(bytes)) return DataLossError("fleet store: corrupt instructions");
  return proto::InstructionsFromProto(list.instructions(), /*require_complete=*/false);
}

}  // namespace pace::server
