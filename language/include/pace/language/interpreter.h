// pace/language/interpreter.h — one interface for everything that turns text into instructions.
//
// The Language service holds an InstructionInterpreter and does not care whether the deterministic parser
// (ParserInterpreter, always available) or a language model with the parser as fallback (LlmInterpreter in
// pace/language/llm_interpreter.h, off by default) answers.
//
//   auto parser = pace::language::ParserInterpreter::Create(pace::language::ParserConfig{});
//   pace::StatusOr<pace::language::ParseResult> r = (*parser)->Interpret("4 left tightens 3, 100");
//
// Threading: Interpret() is const and safe to call from many threads at once on every implementation.
#pragma once

#include <memory>
#include <string_view>
#include <utility>

#include "pace/core/status.h"
#include "pace/language/parser.h"

namespace pace::language {

class InstructionInterpreter {
 public:
  virtual ~InstructionInterpreter() = default;
  // Same contract as InstructionParser::Parse: instructions, or INVALID_ARGUMENT naming what could not
  // be placed; never a guess presented as certain.
  virtual StatusOr<ParseResult> Interpret(std::string_view text) const = 0;
};

// The deterministic parser behind the interface.
class ParserInterpreter final : public InstructionInterpreter {
 public:
  static StatusOr<std::unique_ptr<ParserInterpreter>> Create(const ParserConfig& config);
  StatusOr<ParseResult> Interpret(std::string_view text) const override { return parser_.Parse(text); }

 private:
  explicit ParserInterpreter(InstructionParser parser) : parser_(std::move(parser)) {}
  InstructionParser parser_;
};

}  // namespace pace::language
