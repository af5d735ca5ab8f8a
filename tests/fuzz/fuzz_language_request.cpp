// libFuzzer target: arbitrary bytes as a pace.v1.ParseInstructionRequest, answered as
// Language.ParseInstruction answers it (server/src/server.cpp: the severity_scale check, the deterministic
// parser of that scale, InstructionToProto into the response). A rejection must be INVALID_ARGUMENT with a
// message; every instruction in a response must convert back (InstructionFromProto, as a client decodes
// it) to the same instruction. Built and run by tests/fuzz/run_fuzz.sh language_request; the seeds are the
// inputs of tests/language/corpus.tsv.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "fuzz_proto_support.h"
#include "pace/language/interpreter.h"
#include "pace/proto/convert.h"
#include "pace/v1/language.pb.h"

namespace {

using pace::fuzz::Fail;

void WriteSeeds() {
  const char* root = std::getenv("PACE_FUZZ_SOURCE_DIR");
  if (root == nullptr) return;
  std::ifstream corpus(std::string(root) + "/tests/language/corpus.tsv");
  std::string line;
  int n = 0;
  while (std::getline(corpus, line)) {
    const std::string text = line.substr(0, line.find('\t'));
    if (text.empty() || text[0] == '#') continue;
    pace::v1::ParseInstructionRequest req;
    req.set_text(text);
    req.set_severity_scale(static_cast<pace::v1::SeverityScale>(n % 5));  // every scale
    pace::fuzz::WriteSeed("corpus-" + std::to_string(++n), req.SerializeAsString());
  }
}

// One interpreter per pace.v1.SeverityScale value, as PaceServer::Start builds them (UNSPECIFIED means
// standard).
const std::vector<std::unique_ptr<pace::language::InstructionInterpreter>>& Interpreters() {
  static const auto* interpreters = [] {
    using pace::language::SeverityScale;
    auto* v = new std::vector<std::unique_ptr<pace::language::InstructionInterpreter>>();
    for (SeverityScale scale : {SeverityScale::kStandard, SeverityScale::kStandard, SeverityScale::kReversed,
                                SeverityScale::kStandard7, SeverityScale::kReversed7}) {
      pace::language::ParserConfig config;
      config.severity_scale = scale;
      auto p = pace::language::ParserInterpreter::Create(config);
      if (!p.ok()) Fail("parser: " + p.status().ToString());
      v->push_back(*std::move(p));
    }
    return v;
  }();
  return *interpreters;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) { return pace::fuzz::InitializeMessageTarget(WriteSeeds); }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pace;
  v1::ParseInstructionRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  const int scale = request.severity_scale();
  if (!v1::SeverityScale_IsValid(scale)) return 0;  // the handler's INVALID_ARGUMENT, before parsing
  StatusOr<language::ParseResult> r = Interpreters()[static_cast<size_t>(scale)]->Interpret(request.text());
  if (!r.ok()) {
    fuzz::ExpectRejected(r.status(), "ParseInstruction");
    return 0;
  }
  if (r->instructions.empty()) Fail("ParseInstruction: OK without instructions");
  v1::ParseInstructionResponse response;
  for (const Instruction& in : r->instructions) proto::InstructionToProto(in, response.add_instructions());
  response.set_used_text(r->used_text);
  for (const std::string& w : r->ignored_words) response.add_ignored_words(w);
  for (const std::string& note : r->notes) response.add_notes(note);
  // A client reads the response back from the wire.
  v1::ParseInstructionResponse decoded;
  if (!decoded.ParseFromString(response.SerializeAsString())) Fail("response does not parse");
  StatusOr<std::vector<Instruction>> back =
      proto::InstructionsFromProto(decoded.instructions(), /*require_complete=*/false);
  if (!back.ok()) Fail("a parsed instruction fails InstructionFromProto: " + back.status().ToString());
  if (*back != r->instructions) Fail("parsed instructions change on the wire");
  return 0;
}
