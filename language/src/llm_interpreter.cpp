#include "pace/language/llm_interpreter.h"

#include <httplib.h>

#include <cctype>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <utility>

#include "pace/core/config.h"
#include "pace/core/file.h"

namespace pace::language {

// Generated at configure time from language/prompts/instructions_system.md (see language/CMakeLists.txt).
extern const unsigned char kInstructionsSystemPrompt[];
extern const size_t kInstructionsSystemPromptSize;

std::string BuiltInPrompt() {
  return std::string(reinterpret_cast<const char*>(kInstructionsSystemPrompt), kInstructionsSystemPromptSize);
}

Status LlmConfig::Validate() const {
  if (host.empty()) return InvalidArgumentError("llm.host must not be empty");
  PACE_RETURN_IF_ERROR(CheckCount("llm.port", port, 1, 65535));
  if (path.empty() || path.front() != '/')
    return InvalidArgumentError("llm.path '" + path + "' must start with '/'");
  if (model.empty()) return InvalidArgumentError("llm.model must not be empty");
  PACE_RETURN_IF_ERROR(CheckCount("llm.timeout_ms", timeout_ms, 1, 600000));
  PACE_RETURN_IF_ERROR(CheckCount("llm.max_tokens", max_tokens, 16, 32768));
  return Status::Ok();
}

StatusOr<std::unique_ptr<LlmInterpreter>> LlmInterpreter::Create(const LlmConfig& llm,
                                                                 const ParserConfig& config) {
  PACE_RETURN_IF_ERROR(llm.Validate());
  PACE_ASSIGN_OR_RETURN(InstructionParser parser, InstructionParser::Create(config));
  std::string prompt = BuiltInPrompt();
  if (!llm.prompt_path.empty()) {
    PACE_ASSIGN_OR_RETURN(prompt, ReadFileText("llm.prompt_path", llm.prompt_path));
    if (prompt.empty()) return InvalidArgumentError("llm.prompt_path \"" + llm.prompt_path + "\": is empty");
  }
  return std::unique_ptr<LlmInterpreter>(new LlmInterpreter(llm, std::move(parser), std::move(prompt)));
}

std::string BuildChatRequest(const LlmConfig& llm, const std::string& prompt, std::string_view text) {
  nlohmann::json body = {
      {"model", llm.model},
      {"messages", nlohmann::json::array({{{"role", "system"}, {"content", prompt}},
                                          {{"role", "user"}, {"content", std::string(text)}}})},
      {"temperature", 0},  // the same text must give the same answer
      {"max_tokens", llm.max_tokens},
      {"stream", false},
      {"response_format", {{"type", "json_object"}}},
  };
  // Invalid UTF-8 in the user's text is replaced rather than failing the whole request.
  return body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

namespace {

using nlohmann::json;

Status Bad(const std::string& what) { return InvalidArgumentError("language model answer: " + what); }

std::string_view StripFence(std::string_view s) {
  auto trim = [](std::string_view v) {
    while (!v.empty() && std::isspace(static_cast<unsigned char>(v.front()))) v.remove_prefix(1);
    while (!v.empty() && std::isspace(static_cast<unsigned char>(v.back()))) v.remove_suffix(1);
    return v;
  };
  s = trim(s);
  if (s.size() >= 6 && s.substr(0, 3) == "```" && s.substr(s.size() - 3) == "```") {
    s.remove_suffix(3);
    const size_t nl = s.find('\n');
    s = nl == std::string_view::npos ? std::string_view() : s.substr(nl + 1);
    s = trim(s);
  }
  return s;
}

Status ReadSeverity(const json& obj, const char* key, int lo, int* out, bool required) {
  const auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) return Bad(std::string("\"") + key + "\" is missing");
    return Status::Ok();
  }
  if (!it->is_number_integer()) return Bad(std::string("\"") + key + "\" must be an integer");
  const long long v = it->get<long long>();
  if (v < lo || v > kMaxSeverity) {
    return Bad(std::string("\"") + key + "\" = " + std::to_string(v) + " is outside " + std::to_string(lo) +
               "..6");
  }
  *out = static_cast<int>(v);
  return Status::Ok();
}

Status ReadBool(const json& obj, const char* key, bool* out) {
  const auto it = obj.find(key);
  if (it == obj.end()) return Status::Ok();
  if (!it->is_boolean()) return Bad(std::string("\"") + key + "\" must be true or false");
  *out = it->get<bool>();
  return Status::Ok();
}

Status ReadWords(const json& obj, const char* key, std::vector<std::string>* out) {
  const auto it = obj.find(key);
  if (it == obj.end()) return Status::Ok();
  if (!it->is_array()) return Bad(std::string("\"") + key + "\" must be an array of strings");
  for (const json& w : *it) {
    if (!w.is_string()) return Bad(std::string("\"") + key + "\" must be an array of strings");
    out->push_back(w.get<std::string>());
  }
  return Status::Ok();
}

StatusOr<Instruction> ReadInstruction(const json& obj) {
  static const std::set<std::string> kKeys = {"direction",   "severity",   "distance_m", "distance_bin",
                                              "tightens_to", "opens_to",   "caution",    "dont_cut",
                                              "into",        "long_corner"};
  if (!obj.is_object()) return Bad("an instruction must be an object");
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (!kKeys.count(it.key())) return Bad("unknown key \"" + it.key() + "\"");
  }
  Instruction in;
  const auto dir = obj.find("direction");
  if (dir == obj.end() || !dir->is_string())
    return Bad("\"direction\" must be \"left\", \"right\" or \"straight\"");
  const std::string d = dir->get<std::string>();
  const std::optional<Direction> direction = DirectionFromName(d);
  if (!direction || *direction == Direction::kUnspecified)
    return Bad("\"direction\" \"" + d + "\" must be \"left\", \"right\" or \"straight\"");
  in.direction = *direction;
  PACE_RETURN_IF_ERROR(ReadSeverity(obj, "severity", 1, &in.severity, /*required=*/true));
  PACE_RETURN_IF_ERROR(ReadSeverity(obj, "tightens_to", 0, &in.tightens_to, false));
  PACE_RETURN_IF_ERROR(ReadSeverity(obj, "opens_to", 0, &in.opens_to, false));
  PACE_RETURN_IF_ERROR(ReadBool(obj, "caution", &in.caution));
  PACE_RETURN_IF_ERROR(ReadBool(obj, "dont_cut", &in.dont_cut));
  PACE_RETURN_IF_ERROR(ReadBool(obj, "into", &in.into));
  PACE_RETURN_IF_ERROR(ReadBool(obj, "long_corner", &in.long_corner));
  if (const auto m = obj.find("distance_m"); m != obj.end() && !m->is_null()) {
    if (!m->is_number()) return Bad("\"distance_m\" must be a number or null");
    const double v = m->get<double>();
    if (!std::isfinite(v) || v < 0.0) return Bad("\"distance_m\" must be a finite distance >= 0");
    in.distance_m = v;
  }
  if (const auto b = obj.find("distance_bin"); b != obj.end()) {
    if (!b->is_string()) return Bad("\"distance_bin\" must be a string");
    const std::string s = b->get<std::string>();
    const std::optional<DistanceBin> bin = DistanceBinFromName(s);
    if (!bin) return Bad("\"distance_bin\" \"" + s + "\" must be short, medium, long or unspecified");
    in.distance = *bin;
  }
  if (in.distance_m && in.distance == DistanceBin::kUnspecified)
    in.distance = DistanceBinFromMeters(*in.distance_m);
  if (in.direction == Direction::kStraight && in.severity != kMaxSeverity) {
    return Bad("straight with severity " + std::to_string(in.severity) + " (straight is 6)");
  }
  if (in.tightens_to != 0 && in.tightens_to > in.severity)
    return Bad("\"tightens_to\" is gentler than \"severity\"");
  if (in.opens_to != 0 && in.opens_to < in.severity) return Bad("\"opens_to\" is tighter than \"severity\"");
  if (Status s = ValidateInstruction(in, /*require_complete=*/false); !s.ok()) return Bad(s.message());
  return in;
}

}  // namespace

StatusOr<ParseResult> ResultFromModelAnswer(std::string_view content, const ParserConfig& config) {
  const std::string_view body = StripFence(content);
  json doc = json::parse(body.begin(), body.end(), nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return Bad("not valid JSON");
  if (!doc.is_object()) return Bad("not a JSON object");
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    if (it.key() != "instructions" && it.key() != "ignored_words" && it.key() != "unplaced_words") {
      return Bad("unknown key \"" + it.key() + "\"");
    }
  }
  ParseResult result;
  result.from_language_model = true;
  std::vector<std::string> unplaced;
  PACE_RETURN_IF_ERROR(ReadWords(doc, "ignored_words", &result.ignored_words));
  PACE_RETURN_IF_ERROR(ReadWords(doc, "unplaced_words", &unplaced));
  const auto list = doc.find("instructions");
  if (list == doc.end() || !list->is_array()) return Bad("\"instructions\" must be an array");
  if (!unplaced.empty()) {
    std::string words;
    for (size_t k = 0; k < unplaced.size(); ++k) words += (k ? ", '" : "'") + unplaced[k] + "'";
    return Bad("could not place " + words);
  }
  if (list->empty()) return Bad("no instruction");
  if (list->size() > static_cast<size_t>(config.max_instructions)) {
    return Bad(std::to_string(list->size()) + " instructions, at most " +
               std::to_string(config.max_instructions));
  }
  for (size_t k = 0; k < list->size(); ++k) {
    StatusOr<Instruction> in = ReadInstruction((*list)[k]);
    if (!in.ok()) return in.status().WithPrefix("instructions[" + std::to_string(k) + "]");
    result.instructions.push_back(*in);
  }
  return result;
}

StatusOr<ParseResult> LlmInterpreter::AskModel(std::string_view text) const {
  httplib::Client client(llm_.host, llm_.port);
  const time_t sec = llm_.timeout_ms / 1000;
  const time_t usec = static_cast<time_t>(llm_.timeout_ms % 1000) * 1000;
  client.set_connection_timeout(sec, usec);
  client.set_read_timeout(sec, usec);
  client.set_write_timeout(sec, usec);
  httplib::Headers headers;
  if (!llm_.api_key.empty()) headers.emplace("Authorization", "Bearer " + llm_.api_key);
  const std::string request = BuildChatRequest(llm_, prompt_, text);
  httplib::Result response = client.Post(llm_.path, headers, request, "application/json");
  if (!response) {
    const httplib::Error e = response.error();
    const bool timeout = e == httplib::Error::Read || e == httplib::Error::ConnectionTimeout;
    return Status(
        timeout ? StatusCode::kDeadlineExceeded : StatusCode::kUnavailable,
        "language model at " + llm_.host + ":" + std::to_string(llm_.port) + ": " + httplib::to_string(e));
  }
  if (response->status != 200) {
    return UnavailableError("language model answered HTTP " + std::to_string(response->status));
  }
  json doc = json::parse(response->body, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object()) return Bad("the response is not a JSON object");
  const auto choices = doc.find("choices");
  if (choices == doc.end() || !choices->is_array() || choices->empty() || !(*choices)[0].is_object()) {
    return Bad("the response has no \"choices\"");
  }
  const json& choice = (*choices)[0];
  const auto message = choice.find("message");
  if (message == choice.end() || !message->is_object()) return Bad("the first choice has no \"message\"");
  const auto content = message->find("content");
  if (content == message->end() || !content->is_string()) return Bad("the message has no string \"content\"");
  StatusOr<ParseResult> result = ResultFromModelAnswer(content->get<std::string>(), parser_.config());
  if (result.ok()) result->notes.push_back("interpreted by the language model '" + llm_.model + "'");
  return result;
}

StatusOr<ParseResult> LlmInterpreter::Interpret(std::string_view text) const {
  if (!llm_.enabled) return parser_.Parse(text);
  if (text.size() > parser_.config().max_text_bytes) return parser_.Parse(text);  // the parser's size error
  if (llm_.parser_first) {
    StatusOr<ParseResult> parsed = parser_.Parse(text);
    if (parsed.ok()) return parsed;
    StatusOr<ParseResult> model = AskModel(text);
    if (model.ok()) {
      model->notes.push_back("the parser could not read it: " + parsed.status().message());
      return model;
    }
    return Status(parsed.status().code(),
                  parsed.status().message() + " (language model: " + model.status().message() + ")");
  }
  StatusOr<ParseResult> model = AskModel(text);
  if (model.ok()) return model;
  StatusOr<ParseResult> parsed = parser_.Parse(text);
  if (parsed.ok()) parsed->notes.push_back(model.status().message() + "; the parser answered");
  return parsed;
}

}  // namespace pace::language
