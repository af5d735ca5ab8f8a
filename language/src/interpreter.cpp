#include "pace/language/interpreter.h"

#include <utility>

namespace pace::language {

StatusOr<std::unique_ptr<ParserInterpreter>> ParserInterpreter::Create(const ParserConfig& config) {
  StatusOr<InstructionParser> parser = InstructionParser::Create(config);
  if (!parser.ok()) return parser.status();
  return std::unique_ptr<ParserInterpreter>(new ParserInterpreter(std::move(*parser)));
}

}  // namespace pace::language
