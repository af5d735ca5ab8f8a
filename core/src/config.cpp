#include "pace/core/config.h"

#include <cmath>
#include <sstream>

namespace pace {
namespace {
Status Bad(const std::string& name, double value, const std::string& rule) {
  std::ostringstream m;
  m << name << " = " << value << " " << rule;
  return InvalidArgumentError(m.str());
}
}  // namespace

Status CheckFinite(const std::string& name, double v) {
  return std::isfinite(v) ? Status::Ok() : Bad(name, v, "must be a finite number");
}
Status CheckPositive(const std::string& name, double v) {
  return std::isfinite(v) && v > 0.0 ? Status::Ok() : Bad(name, v, "must be > 0");
}
Status CheckNonNegative(const std::string& name, double v) {
  return std::isfinite(v) && v >= 0.0 ? Status::Ok() : Bad(name, v, "must be >= 0");
}
Status CheckInRange(const std::string& name, double v, double lo, double hi) {
  if (std::isfinite(v) && v >= lo && v <= hi) return Status::Ok();
  std::ostringstream rule;
  rule << "must be in [" << lo << ", " << hi << "]";
  return Bad(name, v, rule.str());
}
Status CheckCount(const std::string& name, long long v, long long lo, long long hi) {
  if (v >= lo && v <= hi) return Status::Ok();
  std::ostringstream m;
  m << name << " = " << v << " must be in " << lo << ".." << hi;
  return InvalidArgumentError(m.str());
}

}  // namespace pace
