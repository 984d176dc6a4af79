#include "sng/check.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace sng {

std::string FormatDouble(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.9g", value);
  return buffer;
}

void CheckFinite(double value, const std::string& field) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(field + ": " + FormatDouble(value) + " is not finite");
  }
}

void CheckPositive(double value, const std::string& field) {
  if (!std::isfinite(value) || !(value > 0.0)) {
    throw std::invalid_argument(field + ": " + FormatDouble(value) + " must be finite and > 0");
  }
}

void CheckNonNegative(double value, const std::string& field) {
  if (!std::isfinite(value) || !(value >= 0.0)) {
    throw std::invalid_argument(field + ": " + FormatDouble(value) + " must be finite and >= 0");
  }
}

void CheckFinite(const Eigen::Vector2d& point, const std::string& field) {
  CheckFinite(point.x(), field + ".x");
  CheckFinite(point.y(), field + ".y");
}

}  // namespace sng
