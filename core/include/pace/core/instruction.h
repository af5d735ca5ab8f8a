// pace/core/instruction.h — symbolic co-pilot instructions ("sharp right in 5 m").
//
// An instruction names the next turn: its direction, its severity (how much the path turns in total) and how
// far ahead it starts. Severity and distance bins follow the paper:
//   severity from the cumulative turn angle |a|: 6: a < 30 deg, 5: < 60, 4: < 90, 3: < 120, 2: < 150,
//   1: a >= 150 (1 is the tightest, a hairpin; 6 is nearly straight). 0 means "not given".
//   distance bin from the arc length d to the turn: short d < 5 m, medium d < 10 m, long d >= 10 m.
// Instructions come in order (the next turn first). The forecaster reads at most kMaxInstructionSlots.
//
//   pace::Instruction sharp_right;                     // "sharp right in 5 m"
//   sharp_right.direction = pace::Direction::kRight;
//   sharp_right.severity = 2;
//   sharp_right.distance = pace::DistanceBin::kMedium;  // 5 m is medium: short is under 5 m
//   sharp_right.distance_m = 5.0;
//   PACE_RETURN_IF_ERROR(pace::ValidateInstruction(sharp_right));
//
// Threading: value types.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pace/core/status.h"

namespace pace {

// Same numeric values as pace.v1.Direction.
enum class Direction : int { kUnspecified = 0, kStraight = 1, kLeft = 2, kRight = 3 };
// Same numeric values as pace.v1.DistanceBin.
enum class DistanceBin : int { kUnspecified = 0, kShort = 1, kMedium = 2, kLong = 3 };

inline constexpr int kMinSeverity = 1;  // tightest (>= 150 deg)
inline constexpr int kMaxSeverity = 6;  // gentlest (< 30 deg)
inline constexpr int kMaxInstructionSlots = 3;
inline constexpr double kShortDistanceLimitM = 5.0;    // d < 5 m is short
inline constexpr double kMediumDistanceLimitM = 10.0;  // d < 10 m is medium, otherwise long

struct Instruction {
  Direction direction = Direction::kUnspecified;
  int severity = 0;  // 1..6, 0 = not given
  DistanceBin distance = DistanceBin::kUnspecified;
  std::optional<double> distance_m;  // exact distance to the turn in metres, when the speaker gave one

  // Modifiers kept for the planner (pace-note vocabulary: language/README.md, "Vocabulary").
  int tightens_to = 0;       // the corner tightens to this severity (0 = does not)
  int opens_to = 0;          // the corner opens to this severity (0 = does not)
  bool caution = false;      // "caution": slow down, something is worse than it looks
  bool dont_cut = false;     // "don't cut": keep off the inside of the corner
  bool into = false;         // "into" / "and": follows the previous instruction immediately
  bool long_corner = false;  // "long": the corner itself is long

  friend bool operator==(const Instruction& a, const Instruction& b);
};

// Severity 1..6 of a turn whose cumulative angle is `degrees` (sign ignored). NaN gives 0.
int SeverityFromTurnDegrees(double degrees);
// Distance bin of an arc length in metres. Negative or NaN gives kUnspecified.
DistanceBin DistanceBinFromMeters(double meters);

const char* DirectionName(Direction d);      // "straight", "left", "right", "unspecified"
const char* DistanceBinName(DistanceBin b);  // "short", "medium", "long", "unspecified"
// The inverses: the value with that name, nullopt for any other text (case-sensitive).
std::optional<Direction> DirectionFromName(std::string_view name);
std::optional<DistanceBin> DistanceBinFromName(std::string_view name);

// Checks enum values are known, severity (and tightens_to / opens_to) in 0..6, distance_m finite and >= 0
// and consistent with the bin when both are given. With `require_complete`, direction, severity and
// distance bin must all be specified (the forecaster's requirement).
Status ValidateInstruction(const Instruction& instruction, bool require_complete = true);
// ValidateInstruction on each element (message names the index) and at most `max_count` elements.
Status ValidateInstructions(const std::vector<Instruction>& instructions, bool require_complete = true,
                            size_t max_count = kMaxInstructionSlots);

// "right 2 short (5 m)": for logs and command-line tools.
std::string ToString(const Instruction& instruction);

}  // namespace pace
