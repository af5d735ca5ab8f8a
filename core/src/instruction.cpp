#include "pace/core/instruction.h"

#include <cmath>
#include <sstream>

namespace pace {

bool operator==(const Instruction& a, const Instruction& b) {
  return a.direction == b.direction && a.severity == b.severity && a.distance == b.distance &&
         a.distance_m == b.distance_m && a.tightens_to == b.tightens_to && a.opens_to == b.opens_to &&
         a.caution == b.caution && a.dont_cut == b.dont_cut && a.into == b.into &&
         a.long_corner == b.long_corner;
}

int SeverityFromTurnDegrees(double degrees) {
  if (std::isnan(degrees)) return 0;
  const double a = std::fabs(degrees);
  if (a < 30.0) return 6;
  if (a < 60.0) return 5;
  if (a < 90.0) return 4;
  if (a < 120.0) return 3;
  if (a < 150.0) return 2;
  return 1;
}

DistanceBin DistanceBinFromMeters(double m) {
  if (std::isnan(m) || m < 0.0) return DistanceBin::kUnspecified;
  if (m < kShortDistanceLimitM) return DistanceBin::kShort;
  if (m < kMediumDistanceLimitM) return DistanceBin::kMedium;
  return DistanceBin::kLong;
}

const char* DirectionName(Direction d) {
  switch (d) {
    case Direction::kStraight:
      return "straight";
    case Direction::kLeft:
      return "left";
    case Direction::kRight:
      return "right";
    case Direction::kUnspecified:
      return "unspecified";
  }
  return "invalid";
}

const char* DistanceBinName(DistanceBin b) {
  switch (b) {
    case DistanceBin::kShort:
      return "short";
    case DistanceBin::kMedium:
      return "medium";
    case DistanceBin::kLong:
      return "long";
    case DistanceBin::kUnspecified:
      return "unspecified";
  }
  return "invalid";
}

std::optional<Direction> DirectionFromName(std::string_view name) {
  for (const Direction d :
       {Direction::kStraight, Direction::kLeft, Direction::kRight, Direction::kUnspecified}) {
    if (name == DirectionName(d)) return d;
  }
  return std::nullopt;
}

std::optional<DistanceBin> DistanceBinFromName(std::string_view name) {
  for (const DistanceBin b :
       {DistanceBin::kShort, DistanceBin::kMedium, DistanceBin::kLong, DistanceBin::kUnspecified}) {
    if (name == DistanceBinName(b)) return b;
  }
  return std::nullopt;
}

namespace {
bool KnownDirection(Direction d) {
  const int v = static_cast<int>(d);
  return v >= 0 && v <= 3;
}
bool KnownBin(DistanceBin b) {
  const int v = static_cast<int>(b);
  return v >= 0 && v <= 3;
}
Status SeverityField(const char* name, int v) {
  if (v < 0 || v > kMaxSeverity) {
    std::ostringstream m;
    m << "instruction: " << name << " " << v << " is outside 1..6 (0 = not given)";
    return InvalidArgumentError(m.str());
  }
  return Status::Ok();
}
}  // namespace

Status ValidateInstruction(const Instruction& in, bool require_complete) {
  if (!KnownDirection(in.direction)) {
    return InvalidArgumentError("instruction: unknown direction value " +
                                std::to_string(static_cast<int>(in.direction)));
  }
  if (!KnownBin(in.distance)) {
    return InvalidArgumentError("instruction: unknown distance bin value " +
                                std::to_string(static_cast<int>(in.distance)));
  }
  PACE_RETURN_IF_ERROR(SeverityField("severity", in.severity));
  PACE_RETURN_IF_ERROR(SeverityField("tightens_to", in.tightens_to));
  PACE_RETURN_IF_ERROR(SeverityField("opens_to", in.opens_to));
  if (in.distance_m.has_value()) {
    const double d = *in.distance_m;
    if (!std::isfinite(d) || d < 0.0) {
      std::ostringstream m;
      m << "instruction: distance_m " << d << " must be a finite distance >= 0 m";
      return InvalidArgumentError(m.str());
    }
    if (in.distance != DistanceBin::kUnspecified && DistanceBinFromMeters(d) != in.distance) {
      std::ostringstream m;
      m << "instruction: distance_m " << d << " m lies in bin " << DistanceBinName(DistanceBinFromMeters(d))
        << " but the distance bin says " << DistanceBinName(in.distance);
      return InvalidArgumentError(m.str());
    }
  }
  if (require_complete) {
    if (in.direction == Direction::kUnspecified)
      return InvalidArgumentError("instruction: direction is unspecified");
    if (in.severity == 0) return InvalidArgumentError("instruction: severity is unspecified (expected 1..6)");
    if (in.distance == DistanceBin::kUnspecified) {
      return InvalidArgumentError("instruction: distance bin is unspecified");
    }
  }
  return Status::Ok();
}

Status ValidateInstructions(const std::vector<Instruction>& list, bool require_complete, size_t max_count) {
  if (list.size() > max_count) {
    return InvalidArgumentError("instructions: " + std::to_string(list.size()) + " given, at most " +
                                std::to_string(max_count) + " are accepted");
  }
  for (size_t i = 0; i < list.size(); ++i) {
    PACE_RETURN_IF_ERROR(
        ValidateInstruction(list[i], require_complete).WithPrefix("instructions[" + std::to_string(i) + "]"));
  }
  return Status::Ok();
}

std::string ToString(const Instruction& in) {
  std::ostringstream s;
  s << DirectionName(in.direction);
  if (in.severity != 0) s << ' ' << in.severity;
  s << ' ' << DistanceBinName(in.distance);
  if (in.distance_m) s << " (" << *in.distance_m << " m)";
  if (in.tightens_to) s << " tightens " << in.tightens_to;
  if (in.opens_to) s << " opens " << in.opens_to;
  if (in.long_corner) s << " long";
  if (in.caution) s << " caution";
  if (in.dont_cut) s << " don't-cut";
  if (in.into) s << " into";
  return s.str();
}

}  // namespace pace
