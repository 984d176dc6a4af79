#include "sng/check.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace sng {

namespace {
[[noreturn]] void Fail(std::string_view field, std::string_view suffix, double value,
                       std::string_view what) {
  throw std::invalid_argument(std::string(field) + std::string(suffix) + ": " +
                              FormatDouble(value) + std::string(what));
}
}  // namespace

std::string FormatDouble(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.9g", value);
  return buffer;
}

void CheckFinite(double value, std::string_view field) {
  if (!std::isfinite(value)) Fail(field, "", value, " is not finite");
}

void CheckPositive(double value, std::string_view field) {
  if (!std::isfinite(value) || !(value > 0.0)) Fail(field, "", value, " must be finite and > 0");
}

void CheckNonNegative(double value, std::string_view field) {
  if (!std::isfinite(value) || !(value >= 0.0)) {
    Fail(field, "", value, " must be finite and >= 0");
  }
}

void CheckFinite(const Eigen::Vector2d& point, std::string_view field) {
  if (!std::isfinite(point.x())) Fail(field, ".x", point.x(), " is not finite");
  if (!std::isfinite(point.y())) Fail(field, ".y", point.y(), " is not finite");
}

}  // namespace sng
