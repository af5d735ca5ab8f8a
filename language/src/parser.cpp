#include "pace/language/parser.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <sstream>
#include <utility>

#include "lexicon.h"
#include "pace/core/config.h"

namespace pace::language {

using internal::LookUpWord;
using internal::RawKind;
using internal::RawToken;
using internal::WordInfo;
using internal::WordKind;

StatusOr<std::string> PaceNoteText(int severity, Direction direction, double distance_m) {
  if (SeverityWord(severity).empty()) {
    return InvalidArgumentError("pace note: severity " + std::to_string(severity) + " is outside 1..6");
  }
  if (direction != Direction::kLeft && direction != Direction::kRight) {
    return InvalidArgumentError("pace note: a turn goes left or right");
  }
  if (!std::isfinite(distance_m) || distance_m < 0) {
    return InvalidArgumentError("pace note: distance " + std::to_string(distance_m) + " m");
  }
  std::ostringstream os;
  os << SeverityWord(severity) << (direction == Direction::kLeft ? " left" : " right") << " in "
     << std::max(1L, std::lround(distance_m)) << " m";
  return os.str();
}

const char* SeverityScaleName(SeverityScale scale) {
  switch (scale) {
    case SeverityScale::kStandard:
      return "standard";
    case SeverityScale::kReversed:
      return "reversed";
    case SeverityScale::kStandard7:
      return "standard7";
    case SeverityScale::kReversed7:
      return "reversed7";
  }
  return "invalid";
}

StatusOr<SeverityScale> SeverityScaleFromName(std::string_view name) {
  for (SeverityScale s : {SeverityScale::kStandard, SeverityScale::kReversed, SeverityScale::kStandard7,
                          SeverityScale::kReversed7}) {
    if (name == SeverityScaleName(s)) return s;
  }
  return InvalidArgumentError("severity scale '" + std::string(name) +
                              "' is not one of standard, reversed, standard7, reversed7");
}

int SeverityScaleMax(SeverityScale scale) {
  return (scale == SeverityScale::kStandard7 || scale == SeverityScale::kReversed7) ? 7 : 6;
}

int ConvertSeverity(int n, SeverityScale scale) {
  if (n < 1 || n > SeverityScaleMax(scale)) return 0;
  switch (scale) {
    case SeverityScale::kStandard:
      return n;
    case SeverityScale::kReversed:
      return 7 - n;
    case SeverityScale::kReversed7:
      n = 8 - n;
      [[fallthrough]];
    case SeverityScale::kStandard7: {
      // 1..7 onto 1..6 linearly, (n - 1) * 5 / 6 + 1, rounded to the nearest; the one tie (n = 4 -> 3.5)
      // goes to the tighter 3, because a robot that expects a tighter corner slows down, the safe error.
      const int twelfths = (n - 1) * 10;  // (n - 1) * 5 / 6 in twelfths, to stay in integers
      int s = twelfths / 12;              // floor((n - 1) * 5 / 6)
      if (twelfths % 12 > 6) ++s;         // past the half: round up; exactly half: stay tighter
      return s + 1;
    }
  }
  return 0;
}

Status ParserConfig::Validate() const {
  const int scale = static_cast<int>(severity_scale);
  if (scale < 0 || scale > 3) {
    return InvalidArgumentError("language.severity_scale = " + std::to_string(scale) +
                                " is not a known scale");
  }
  PACE_RETURN_IF_ERROR(
      CheckCount("language.unstated_turn_severity", unstated_turn_severity, 0, kMaxSeverity));
  PACE_RETURN_IF_ERROR(CheckCount("language.max_instructions", max_instructions, 1, 64));
  PACE_RETURN_IF_ERROR(
      CheckCount("language.max_text_bytes", static_cast<long long>(max_text_bytes), 1, 1 << 20));
  PACE_RETURN_IF_ERROR(CheckPositive("language.max_distance_m", max_distance_m));
  PACE_RETURN_IF_ERROR(CheckInRange("language.max_angle_deg", max_angle_deg, 1.0, 3600.0));
  return Status::Ok();
}

namespace {

// ---------------------------------------------------------------------------------------------------------
// Phrase level: raw tokens become meaning-bearing tokens; multi-word forms are joined here.

enum class Sem {
  kDirection,
  kSeverity,  // a severity word: value = severity
  kNumber,    // a bare number, placed later (severity next to a direction, distance when >= 7)
  kDistance,  // value = metres
  kAngle,     // value = degrees
  kOrdinal,   // value = 1, 2, ...
  kTightens,  // target = severity it tightens to (0 = not given)
  kOpens,     // target = severity it opens to (0 = not given)
  kCaution,
  kDontCut,
  kLong,
  kShort,
  kComma,    // , ; : . ! ?
  kThen,     // then / and then / after that
  kInto,     // into / and / now
  kFiller,   // used, no meaning
  kIgnored,  // known, cannot be expressed
  kUnknown,
  kPlaced,  // a bare number already placed as a severity
};

struct Token {
  Sem sem = Sem::kFiller;
  double value = 0.0;
  bool integer = false;
  int target = 0;           // tightens / opens target on the project's scale
  std::string target_text;  // the word(s) naming the target, for errors
  Direction direction = Direction::kUnspecified;
  size_t first = 0, last = 0;  // raw token range [first, last]
};

// What a word means on its own, for the kinds that take no words after them (prepositions, "tightens" and
// "opens" read on). Kinds not listed (units, "degrees", lone number words, unknown words) mean kUnknown.
constexpr std::pair<WordKind, Sem> kPlainSem[] = {
    {WordKind::kDirection, Sem::kDirection}, {WordKind::kSeverity, Sem::kSeverity},
    {WordKind::kCaution, Sem::kCaution},     {WordKind::kLong, Sem::kLong},
    {WordKind::kShort, Sem::kShort},         {WordKind::kInto, Sem::kInto},
    {WordKind::kThen, Sem::kThen},           {WordKind::kOrdinal, Sem::kOrdinal},
    {WordKind::kApprox, Sem::kFiller},       {WordKind::kFiller, Sem::kFiller},
    {WordKind::kIgnored, Sem::kIgnored},
};

Sem PlainSem(WordKind kind) {
  for (const auto& [k, sem] : kPlainSem) {
    if (k == kind) return sem;
  }
  return Sem::kUnknown;
}

bool IsWord(const std::vector<RawToken>& raw, size_t i, std::string_view w) {
  return i < raw.size() && raw[i].kind == RawKind::kWord && raw[i].lower == w;
}

WordInfo Info(const std::vector<RawToken>& raw, size_t i) {
  if (i >= raw.size() || raw[i].kind != RawKind::kWord) return WordInfo{};
  return LookUpWord(raw[i].lower);
}

bool IsNumberWord(const std::vector<RawToken>& raw, size_t i) {
  return Info(raw, i).kind == WordKind::kNumberWord;
}

// A number spelt in words starting at raw[i]: "twelve", "twenty five", "one hundred and fifty", "a hundred",
// "two thousand". Returns the number of raw tokens used (0 = none) and the value.
size_t ParseNumberWords(const std::vector<RawToken>& raw, size_t i, double* value) {
  enum State { kStart, kAfterUnit, kAfterTeen, kAfterTens, kAfterHundred, kAfterThousand, kAfterAnd };
  State state = kStart;
  double total = 0.0, current = 0.0;
  size_t k = i;
  bool any = false;
  if (IsWord(raw, k, "a") && (IsWord(raw, k + 1, "hundred") || IsWord(raw, k + 1, "thousand"))) {
    current = 1.0;
    state = kAfterUnit;
    ++k;
  }
  while (k < raw.size()) {
    const WordInfo w = Info(raw, k);
    if (w.kind == WordKind::kNumberWord) {
      const double v = w.value;
      if (v == 100.0) {
        if (state != kAfterUnit && state != kAfterTeen) break;
        current *= 100.0;
        state = kAfterHundred;
      } else if (v == 1000.0) {
        if (state == kStart || state == kAfterThousand || state == kAfterAnd) break;
        total += current * 1000.0;
        current = 0.0;
        state = kAfterThousand;
      } else if (v >= 20.0) {  // twenty .. ninety
        if (state != kStart && state != kAfterHundred && state != kAfterThousand && state != kAfterAnd) break;
        current += v;
        state = kAfterTens;
      } else if (v >= 10.0 || v == 0.0) {  // ten .. nineteen, zero
        if (state != kStart && state != kAfterHundred && state != kAfterThousand && state != kAfterAnd) break;
        if (v == 0.0 && state != kStart) break;
        current += v;
        state = kAfterTeen;
      } else {  // one .. nine
        if (state != kStart && state != kAfterTens && state != kAfterHundred && state != kAfterThousand &&
            state != kAfterAnd) {
          break;
        }
        current += v;
        state = kAfterUnit;
      }
      any = true;
      ++k;
      continue;
    }
    // "one hundred and fifty": "and" belongs to the number only between hundreds/thousands and a smaller one.
    if ((state == kAfterHundred || state == kAfterThousand) && IsWord(raw, k, "and") &&
        IsNumberWord(raw, k + 1)) {
      const double next = Info(raw, k + 1).value;
      if (next < 100.0 && next > 0.0) {
        state = kAfterAnd;
        ++k;
        continue;
      }
    }
    break;
  }
  if (!any || state == kAfterAnd) return 0;
  *value = total + current;
  return k - i;
}

// "and a half" after a number.
size_t ParseHalf(const std::vector<RawToken>& raw, size_t i) {
  if (IsWord(raw, i, "and") && IsWord(raw, i + 1, "a") && IsWord(raw, i + 2, "half")) return 3;
  return 0;
}

// An ordinal suffix after digits: 1st, 2nd, 3rd, 4th.
bool IsOrdinalSuffix(const std::vector<RawToken>& raw, size_t i) {
  return IsWord(raw, i, "st") || IsWord(raw, i, "nd") || IsWord(raw, i, "rd") || IsWord(raw, i, "th");
}

// Reads a number (digits or words) at raw[i] with what follows it: unit (distance), degrees (angle), ordinal
// suffix, "and a half". Returns tokens used (0 = no number here) and fills `out`.
size_t ParseQuantity(const std::vector<RawToken>& raw, size_t i, Token* out) {
  double value = 0.0;
  bool integer = true;
  size_t k = i;
  if (i < raw.size() && raw[i].kind == RawKind::kNumber) {
    value = raw[i].number;
    integer = raw[i].integer;
    k = i + 1;
  } else {
    const size_t used = ParseNumberWords(raw, i, &value);
    if (used == 0) return 0;
    k = i + used;
  }
  if (const size_t half = ParseHalf(raw, k); half > 0) {
    value += 0.5;
    integer = false;
    k += half;
  }
  out->value = value;
  out->integer = integer;
  out->first = i;
  const WordInfo next = Info(raw, k);
  if (next.kind == WordKind::kUnit) {
    out->sem = Sem::kDistance;
    out->value = value * next.value;
    out->last = k;
    return k + 1 - i;
  }
  if (next.kind == WordKind::kDegrees) {
    out->sem = Sem::kAngle;
    out->last = k;
    return k + 1 - i;
  }
  if (raw[i].kind == RawKind::kNumber && integer && k == i + 1 && IsOrdinalSuffix(raw, k)) {
    out->sem = Sem::kOrdinal;
    out->last = k;
    return k + 1 - i;
  }
  out->sem = Sem::kNumber;
  out->last = k - 1;
  return k - i;
}

// Phrases of several words that mean one thing together, tried in this order before the words alone.
struct MultiWord {
  std::array<std::string_view, 3> words;  // empty tail: a shorter phrase
  Sem sem;
  double value;
};
constexpr MultiWord kMultiWords[] = {
    {{"dont", "cut", ""}, Sem::kDontCut, 0},
    {{"no", "cut", ""}, Sem::kDontCut, 0},
    {{"do", "not", "cut"}, Sem::kDontCut, 0},
    {{"u", "turn", ""}, Sem::kSeverity, 1},
    // An open or tight hairpin is still a hairpin: severity is the turn angle (>= 150 deg), not the radius.
    {{"open", "hairpin", ""}, Sem::kSeverity, 1},
    {{"tight", "hairpin", ""}, Sem::kSeverity, 1},
    {{"double", "caution", ""}, Sem::kCaution, 0},
    {{"triple", "caution", ""}, Sem::kCaution, 0},
    {{"and", "then", ""}, Sem::kThen, 0},
    {{"after", "that", ""}, Sem::kThen, 0},
    {{"followed", "by", ""}, Sem::kThen, 0},
    // "right away": the adverb, not the direction. ("right now" stays "right" + "now": "hard right now".)
    {{"right", "away", ""}, Sem::kInto, 0},
};

// The raw tokens used by the multi-word phrase starting at i (0: none); fills out's meaning and range.
size_t MatchMultiWord(const std::vector<RawToken>& raw, size_t i, Token* out) {
  for (const MultiWord& m : kMultiWords) {
    size_t n = 0;
    while (n < m.words.size() && !m.words[n].empty() && IsWord(raw, i + n, m.words[n])) ++n;
    if (n < m.words.size() && !m.words[n].empty()) continue;
    out->sem = m.sem;
    out->value = m.value;
    out->last = i + n - 1;
    return n;
  }
  return 0;
}

struct Phrased {
  std::vector<Token> tokens;
};

// Turns raw tokens into meaning-bearing tokens.
Phrased Phrase(const std::vector<RawToken>& raw, SeverityScale scale) {
  Phrased p;
  std::vector<Token>& out = p.tokens;
  size_t i = 0;
  while (i < raw.size()) {
    Token t;
    t.first = t.last = i;
    if (raw[i].kind == RawKind::kSeparator) {
      t.sem = Sem::kComma;
      out.push_back(t);
      ++i;
      continue;
    }
    // Numbers first ("a hundred" starts with a filler word).
    if (const size_t used = ParseQuantity(raw, i, &t); used > 0) {
      out.push_back(t);
      i += used;
      continue;
    }
    const std::string& w = raw[i].lower;
    // Multi-word forms.
    if (const size_t used = MatchMultiWord(raw, i, &t); used > 0) {
      out.push_back(t);
      i += used;
      continue;
    }
    const WordInfo info = LookUpWord(w);
    switch (info.kind) {
      case WordKind::kPreposition: {
        // "in 5 m", "after about 12 metres", "for 20": a number after a preposition is a distance, with or
        // without a unit (metres when none is given).
        size_t k = i + 1;
        while (Info(raw, k).kind == WordKind::kApprox) ++k;
        Token q;
        if (const size_t used = ParseQuantity(raw, k, &q);
            used > 0 && (q.sem == Sem::kNumber || q.sem == Sem::kDistance)) {
          q.sem = Sem::kDistance;
          q.first = i;
          out.push_back(q);
          i = k + used;
          continue;
        }
        t.sem = Sem::kFiller;
        break;
      }
      case WordKind::kTightens:
      case WordKind::kOpens: {
        t.sem = info.kind == WordKind::kTightens ? Sem::kTightens : Sem::kOpens;
        size_t k = i + 1;
        if (IsWord(raw, k, "to")) ++k;
        Token q;
        if (const size_t used = ParseQuantity(raw, k, &q); used > 0 && q.sem == Sem::kNumber) {
          const int n = (q.integer && q.value >= 1 && q.value <= 7) ? static_cast<int>(q.value) : 0;
          t.target = ConvertSeverity(n, scale);
          t.target_text.clear();
          for (size_t r = k; r < k + used; ++r) t.target_text += (r > k ? " " : "") + raw[r].lower;
          if (t.target == 0) t.target = -1;  // a number off the scale: an error later, naming it
          t.last = k + used - 1;
          out.push_back(t);
          i = k + used;
          continue;
        }
        const WordInfo sev = Info(raw, k);
        if (sev.kind == WordKind::kSeverity) {
          t.target = static_cast<int>(sev.value);
          t.target_text = raw[k].lower;
          t.last = k;
          out.push_back(t);
          i = k + 1;
          continue;
        }
        break;
      }
      default:
        // A word that means something on its own (kPlainSem). A unit or "degrees" without a number, or a
        // number word that did not form a number ("hundred" alone), has nothing to attach to: kUnknown.
        t.sem = PlainSem(info.kind);
        if (info.kind == WordKind::kDirection) t.direction = info.direction;
        if (info.kind == WordKind::kSeverity || info.kind == WordKind::kOrdinal) t.value = info.value;
        // "now" may also close a note: "hard right now".
        if (info.kind == WordKind::kInto) t.value = (w == "now" || w == "immediately") ? 1.0 : 0.0;
        break;
    }
    if (w == "a") t.sem = Sem::kFiller;  // the article (numbers starting with "a" were taken above)
    out.push_back(t);
    ++i;
  }
  return p;
}

// ---------------------------------------------------------------------------------------------------------
// Note level: every token is placed on one instruction (a "note") or reported.

struct Note {
  size_t dir_index = 0;  // index in tokens
  Direction direction = Direction::kUnspecified;
  int severity = 0;
  std::string severity_word;  // the words that set it, for conflict errors
  std::optional<double> distance_m;
  std::string distance_word;
  int tightens_to = 0;  // -1: given without a target
  int opens_to = 0;
  std::string tightens_word, opens_word;
  bool caution = false, dont_cut = false, long_corner = false, short_corner = false;
  bool into = false;     // follows the previous note at once
  bool at_once = false;  // into / now before it: short distance when none is given
};

class NoteBuilder {
 public:
  NoteBuilder(std::string_view text, const std::vector<RawToken>& raw, std::vector<Token> tokens,
              const ParserConfig& config)
      : text_(text), raw_(raw), tokens_(std::move(tokens)), config_(config) {}

  StatusOr<ParseResult> Build();

 private:
  std::string Words(const Token& t) const {
    const size_t b = raw_[t.first].begin, e = raw_[t.last].end;
    return std::string(text_.substr(b, e - b));
  }
  std::string Quoted(const Token& t) const { return "'" + Words(t) + "'"; }
  std::string QuotedText() const {
    constexpr size_t kMax = 80;
    std::string s(text_.substr(0, kMax));
    if (text_.size() > kMax) s += "...";
    return "\"" + s + "\"";
  }
  Status Error(const std::string& what) const {
    return InvalidArgumentError("language: " + what + " in " + QuotedText());
  }

  bool IsBoundary(size_t i) const {
    const Sem s = tokens_[i].sem;
    return s == Sem::kComma || s == Sem::kThen || s == Sem::kInto;
  }
  bool IsClauseBoundary(size_t i) const {
    const Sem s = tokens_[i].sem;
    return s == Sem::kThen || s == Sem::kInto;
  }
  int NoteAt(size_t token_index) const {
    for (size_t n = 0; n < notes_.size(); ++n) {
      if (notes_[n].dir_index == token_index) return static_cast<int>(n);
    }
    return -1;
  }

  // The note of the nearest direction token before (Prev) or after (Next) token i; -1 when a token that
  // `stops` comes first (tested after the direction check: no stop rule stops at a direction).
  template <class Stops>
  int PrevDirection(size_t i, Stops stops) const {
    for (size_t k = i; k-- > 0;) {
      if (tokens_[k].sem == Sem::kDirection) return NoteAt(k);
      if (stops(k)) return -1;
    }
    return -1;
  }
  template <class Stops>
  int NextDirection(size_t i, Stops stops) const {
    for (size_t k = i + 1; k < tokens_.size(); ++k) {
      if (tokens_[k].sem == Sem::kDirection) return NoteAt(k);
      if (stops(k)) return -1;
    }
    return -1;
  }
  // Candidate notes for the token at i, in order of preference.
  int PrevInSegment(size_t i) const;
  int NextInSegment(size_t i) const;
  int DirectlyNext(size_t i) const;
  int PrevInClause(size_t i) const;
  int NextNote(size_t i) const;
  int AdjacentPrev(size_t i) const;
  int AdjacentNext(size_t i) const;

  Status PlaceSeverity(size_t i, int severity, const std::vector<int>& candidates);
  Status PlaceDistance(size_t i, double meters);
  Status Finish(ParseResult* result);

  std::string_view text_;
  const std::vector<RawToken>& raw_;
  std::vector<Token> tokens_;
  const ParserConfig& config_;
  std::vector<Note> notes_;
  std::vector<bool> raw_ignored_;
};

int NoteBuilder::PrevInSegment(size_t i) const {
  return PrevDirection(i, [&](size_t k) { return IsBoundary(k); });
}

int NoteBuilder::NextInSegment(size_t i) const {
  return NextDirection(i, [&](size_t k) { return IsBoundary(k); });
}

// The direction a pre-modifier qualifies: the next direction, reached over filler and other pre-modifiers
// only ("the second sharp left", "caution hairpin right").
int NoteBuilder::DirectlyNext(size_t i) const {
  return NextDirection(i, [&](size_t k) {
    const Sem s = tokens_[k].sem;
    return s != Sem::kFiller && s != Sem::kSeverity && s != Sem::kOrdinal && s != Sem::kCaution &&
           s != Sem::kIgnored;
  });
}

// The last note before i, crossing commas but not then / into.
int NoteBuilder::PrevInClause(size_t i) const {
  return PrevDirection(i, [&](size_t k) { return IsClauseBoundary(k); });
}

int NoteBuilder::NextNote(size_t i) const {
  return NextDirection(i, [](size_t) { return false; });
}

// A direction right next to i, over filler words only ("left 4", "4 left", "left turn 4").
int NoteBuilder::AdjacentPrev(size_t i) const {
  return PrevDirection(i, [&](size_t k) { return tokens_[k].sem != Sem::kFiller; });
}

int NoteBuilder::AdjacentNext(size_t i) const {
  return NextDirection(i, [&](size_t k) { return tokens_[k].sem != Sem::kFiller; });
}

Status NoteBuilder::PlaceSeverity(size_t i, int severity, const std::vector<int>& candidates) {
  int first = -1;
  for (int c : candidates) {
    if (c < 0) continue;
    if (first < 0) first = c;
    Note& n = notes_[static_cast<size_t>(c)];
    if (n.severity == 0 || n.severity == severity) {
      n.severity = severity;
      if (!n.severity_word.empty()) n.severity_word += " and ";
      n.severity_word += Quoted(tokens_[i]);
      return Status::Ok();
    }
  }
  if (first < 0) return Error("could not place " + Quoted(tokens_[i]) + " (no direction for it)");
  const Note& n = notes_[static_cast<size_t>(first)];
  return Error(Quoted(tokens_[i]) + " and " + n.severity_word + " give two severities for " +
               Quoted(tokens_[n.dir_index]));
}

Status NoteBuilder::PlaceDistance(size_t i, double meters) {
  if (!std::isfinite(meters) || meters > config_.max_distance_m) {
    std::ostringstream m;
    m << "distance " << Quoted(tokens_[i]) << " is more than " << config_.max_distance_m << " m";
    return Error(m.str());
  }
  const int prev_seg = PrevInSegment(i);
  const std::vector<int> candidates = prev_seg >= 0
                                          ? std::vector<int>{prev_seg, NextInSegment(i)}
                                          : std::vector<int>{NextInSegment(i), PrevInClause(i), NextNote(i)};
  int first = -1;
  for (int c : candidates) {
    if (c < 0) continue;
    if (first < 0) first = c;
    Note& n = notes_[static_cast<size_t>(c)];
    if (!n.distance_m) {
      n.distance_m = meters;
      n.distance_word = Quoted(tokens_[i]);
      return Status::Ok();
    }
  }
  if (first < 0) return Error("could not place " + Quoted(tokens_[i]) + " (no direction for it)");
  const Note& n = notes_[static_cast<size_t>(first)];
  return Error(Quoted(tokens_[i]) + " and " + n.distance_word + " give two distances for " +
               Quoted(tokens_[n.dir_index]));
}

StatusOr<ParseResult> NoteBuilder::Build() {
  ParseResult result;
  raw_ignored_.assign(raw_.size(), false);

  // Unknown words fail the text (or are reported, when the caller asked for that).
  std::vector<std::string> unknown;
  for (const Token& t : tokens_) {
    if (t.sem == Sem::kUnknown) unknown.push_back(Quoted(t));
  }
  if (!unknown.empty() && config_.reject_unknown_words) {
    std::string list;
    for (size_t k = 0; k < unknown.size(); ++k) list += (k ? ", " : "") + unknown[k];
    return Error("could not place " + list);
  }

  for (size_t i = 0; i < tokens_.size(); ++i) {
    if (tokens_[i].sem == Sem::kDirection) {
      Note n;
      n.dir_index = i;
      n.direction = tokens_[i].direction;
      notes_.push_back(n);
    }
  }
  if (notes_.empty()) {
    return Error("no direction (left, right or straight) found");
  }
  if (notes_.size() > static_cast<size_t>(config_.max_instructions)) {
    return Error(std::to_string(notes_.size()) + " instructions given, at most " +
                 std::to_string(config_.max_instructions) + " are accepted");
  }

  auto ignore = [&](const Token& t, const std::string& note) {
    for (size_t r = t.first; r <= t.last; ++r) raw_ignored_[r] = true;
    result.ignored_words.push_back(Words(t));
    if (!note.empty()) result.notes.push_back(note);
  };

  // Pass 1: bare numbers. Next to a direction and on the scale: a severity; otherwise 7 or more: a distance.
  const int scale_max = SeverityScaleMax(config_.severity_scale);
  for (size_t i = 0; i < tokens_.size(); ++i) {
    Token& t = tokens_[i];
    if (t.sem != Sem::kNumber) continue;
    const int before = AdjacentPrev(i), after = AdjacentNext(i);
    if (t.integer && t.value >= 1 && t.value <= scale_max && (before >= 0 || after >= 0)) {
      const int s = ConvertSeverity(static_cast<int>(t.value), config_.severity_scale);
      // Between two directions ("left 4 right 3"), the number goes to the one that has no severity yet,
      // the earlier first.
      std::vector<int> candidates;
      if (before >= 0 && notes_[static_cast<size_t>(before)].severity == 0) candidates.push_back(before);
      if (after >= 0) candidates.push_back(after);
      if (before >= 0) candidates.push_back(before);
      PACE_RETURN_IF_ERROR(PlaceSeverity(i, s, candidates));
      t.sem = Sem::kPlaced;
      continue;
    }
    if (t.value >= 7.0) {
      t.sem = Sem::kDistance;  // a bare number of 7 or more is a distance in m (language/README.md, rule 2)
      continue;
    }
    return Error("could not place " + Quoted(t) +
                 " (a severity number must stand next to its direction; a distance needs a unit or 'in')");
  }

  // Pass 2: severity words and angles.
  for (size_t i = 0; i < tokens_.size(); ++i) {
    const Token& t = tokens_[i];
    if (t.sem == Sem::kSeverity) {
      PACE_RETURN_IF_ERROR(
          PlaceSeverity(i, static_cast<int>(t.value),
                        {DirectlyNext(i), PrevInSegment(i), NextInSegment(i), PrevInClause(i), NextNote(i)}));
    } else if (t.sem == Sem::kAngle) {
      if (!std::isfinite(t.value) || t.value > config_.max_angle_deg) {
        std::ostringstream m;
        m << "angle " << Quoted(t) << " is more than " << config_.max_angle_deg << " degrees";
        return Error(m.str());
      }
      PACE_RETURN_IF_ERROR(
          PlaceSeverity(i, SeverityFromTurnDegrees(t.value),
                        {DirectlyNext(i), PrevInSegment(i), NextInSegment(i), PrevInClause(i), NextNote(i)}));
    }
  }

  // Pass 3: distances, modifiers, connectors, ordinals, ignored words.
  for (size_t i = 0; i < tokens_.size(); ++i) {
    const Token& t = tokens_[i];
    switch (t.sem) {
      case Sem::kDistance:
        PACE_RETURN_IF_ERROR(PlaceDistance(i, t.value));
        break;
      case Sem::kTightens:
      case Sem::kOpens:
      case Sem::kLong:
      case Sem::kShort:
      case Sem::kDontCut:
      case Sem::kCaution: {
        const std::vector<int> order =
            t.sem == Sem::kCaution
                ? std::vector<int>{DirectlyNext(i), PrevInSegment(i), NextInSegment(i), PrevInClause(i),
                                   NextNote(i)}
                : std::vector<int>{PrevInSegment(i), NextInSegment(i), PrevInClause(i), NextNote(i)};
        int target = -1;
        for (int c : order) {
          if (c >= 0) {
            target = c;
            break;
          }
        }
        if (target < 0) return Error("could not place " + Quoted(t) + " (no direction for it)");
        Note& n = notes_[static_cast<size_t>(target)];
        if (t.sem == Sem::kTightens || t.sem == Sem::kOpens) {
          if (t.target < 0) {
            return Error(Quoted(t) + ": '" + t.target_text + "' is not a severity on the " +
                         SeverityScaleName(config_.severity_scale) + " scale");
          }
          int& field = t.sem == Sem::kTightens ? n.tightens_to : n.opens_to;
          std::string& word = t.sem == Sem::kTightens ? n.tightens_word : n.opens_word;
          if (field != 0)
            return Error(Quoted(t) + " and " + word + " both modify " + Quoted(tokens_[n.dir_index]));
          field = t.target == 0 ? -1 : t.target;
          word = Quoted(t);
        } else if (t.sem == Sem::kLong) {
          if (n.short_corner)
            return Error(Quoted(t) + " contradicts 'short' for " + Quoted(tokens_[n.dir_index]));
          n.long_corner = true;
        } else if (t.sem == Sem::kShort) {
          if (n.long_corner)
            return Error(Quoted(t) + " contradicts 'long' for " + Quoted(tokens_[n.dir_index]));
          n.short_corner = true;
        } else if (t.sem == Sem::kDontCut) {
          n.dont_cut = true;
        } else {
          n.caution = true;
        }
        break;
      }
      case Sem::kInto: {
        const int next = NextNote(i);
        if (next < 0) {
          // A trailing "now" ("hard right now") says the last note comes at once; a trailing "into" / "and"
          // announces a note this text does not contain.
          const int prev = PrevInClause(i);
          if (t.value == 1.0 && prev >= 0) {
            notes_[static_cast<size_t>(prev)].at_once = true;
            break;
          }
          ignore(t, Quoted(t) + ": no instruction follows it in this text");
          break;
        }
        Note& n = notes_[static_cast<size_t>(next)];
        n.at_once = true;
        n.into = next > 0;  // the first instruction has no previous one to follow
        break;
      }
      case Sem::kOrdinal:
        if (t.value >= 2) {
          ignore(t, Quoted(t) +
                        ": an instruction cannot say which opening to take; only its direction, "
                        "severity and distance are used");
        }
        break;
      case Sem::kIgnored:
        ignore(t, "");
        break;
      case Sem::kUnknown:
        ignore(t, Quoted(t) + ": unknown word ignored");
        break;
      default:
        break;
    }
  }
  PACE_RETURN_IF_ERROR(Finish(&result));

  if (!result.ignored_words.empty()) {
    for (size_t r = 0; r < raw_.size(); ++r) {
      if (raw_ignored_[r] || raw_[r].kind == RawKind::kSeparator) continue;
      if (!result.used_text.empty()) result.used_text += ' ';
      result.used_text.append(text_.substr(raw_[r].begin, raw_[r].end - raw_[r].begin));
    }
  }
  return result;
}

Status NoteBuilder::Finish(ParseResult* result) {
  for (size_t k = 0; k < notes_.size(); ++k) {
    Note& n = notes_[k];
    const std::string name = "instructions[" + std::to_string(k) + "] " + Quoted(tokens_[n.dir_index]);
    Instruction in;
    in.direction = n.direction;
    if (n.direction == Direction::kStraight) {
      // Straight means a cumulative turn under 30 degrees: severity 6 by definition.
      if (n.severity != 0 && n.severity != kMaxSeverity) {
        return Error(n.severity_word + " gives severity " + std::to_string(n.severity) + " to " +
                     Quoted(tokens_[n.dir_index]) + ", which can only be 6");
      }
      if (n.tightens_to != 0 || n.opens_to != 0) {
        return Error((n.tightens_to ? n.tightens_word : n.opens_word) + " cannot modify " +
                     Quoted(tokens_[n.dir_index]));
      }
      n.severity = kMaxSeverity;
    } else if (n.severity == 0 && config_.unstated_turn_severity > 0) {
      n.severity = config_.unstated_turn_severity;
      result->notes.push_back(name + ": no severity given, " + std::to_string(n.severity) + " assumed");
    }
    in.severity = n.severity;
    if (n.tightens_to == -1) {
      if (n.severity == 0) return Error(n.tightens_word + " needs a severity to tighten from");
      n.tightens_to = std::max(kMinSeverity, n.severity - 1);
      result->notes.push_back(name + ": tightens without a severity, one step tighter (" +
                              std::to_string(n.tightens_to) + ") assumed");
    }
    if (n.opens_to == -1) {
      if (n.severity == 0) return Error(n.opens_word + " needs a severity to open from");
      n.opens_to = std::min(kMaxSeverity, n.severity + 1);
      result->notes.push_back(name + ": opens without a severity, one step gentler (" +
                              std::to_string(n.opens_to) + ") assumed");
    }
    if (n.tightens_to != 0) {
      if (n.severity != 0 && n.tightens_to > n.severity) {
        return Error(n.tightens_word + " is gentler than severity " + std::to_string(n.severity) + " of " +
                     Quoted(tokens_[n.dir_index]));
      }
      // "tightens to N": the tighter severity is the instruction's (language/README.md, "tightens / opens");
      // the modifier stays.
      in.severity = n.severity == 0 ? n.tightens_to : std::min(n.severity, n.tightens_to);
    }
    if (n.opens_to != 0 && n.severity != 0 && n.opens_to < n.severity) {
      return Error(n.opens_word + " is tighter than severity " + std::to_string(n.severity) + " of " +
                   Quoted(tokens_[n.dir_index]));
    }
    in.tightens_to = n.tightens_to;
    in.opens_to = n.opens_to;
    in.caution = n.caution;
    in.dont_cut = n.dont_cut;
    in.long_corner = n.long_corner;
    in.into = n.into;
    if (n.distance_m) {
      in.distance_m = *n.distance_m;
      in.distance = DistanceBinFromMeters(*n.distance_m);
    } else if (n.at_once) {
      in.distance = DistanceBin::kShort;  // "into" / "and" / "now": the note follows at once
    } else {
      result->notes.push_back(name + ": no distance given, distance bin left unspecified");
    }
    if (Status s = ValidateInstruction(in, /*require_complete=*/false); !s.ok()) {
      return InternalError("language: built an invalid instruction: " + s.message());
    }
    result->instructions.push_back(in);
  }
  return Status::Ok();
}

}  // namespace

StatusOr<InstructionParser> InstructionParser::Create(const ParserConfig& config) {
  PACE_RETURN_IF_ERROR(config.Validate());
  return InstructionParser(config);
}

StatusOr<ParseResult> InstructionParser::Parse(std::string_view text) const {
  if (text.size() > config_.max_text_bytes) {
    return InvalidArgumentError("language: text is " + std::to_string(text.size()) + " bytes, at most " +
                                std::to_string(config_.max_text_bytes) + " are accepted");
  }
  const std::vector<RawToken> raw = internal::Lex(text);
  const bool has_words =
      std::any_of(raw.begin(), raw.end(), [](const RawToken& t) { return t.kind != RawKind::kSeparator; });
  if (!has_words) return InvalidArgumentError("language: the text has no words");
  Phrased phrased = Phrase(raw, config_.severity_scale);
  NoteBuilder builder(text, raw, std::move(phrased.tokens), config_);
  return builder.Build();
}

StatusOr<ParseResult> ParseInstructions(std::string_view text, const ParserConfig& config) {
  PACE_ASSIGN_OR_RETURN(InstructionParser parser, InstructionParser::Create(config));
  return parser.Parse(text);
}

}  // namespace pace::language
