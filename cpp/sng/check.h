#pragma once

// Input checks shared by the SNG core: each throws std::invalid_argument naming the field and the
// offending value, so that a caller (a node, a dataset script) can log one clear line. The field
// is a string_view so that a passing check costs no allocation (they run on every call).

#include <string>
#include <string_view>

#include <Eigen/Core>

namespace sng {

// "%.9g" of a double ("nan", "inf" and "-inf" included).
std::string FormatDouble(double value);

// Throws unless `value` is finite.
void CheckFinite(double value, std::string_view field);

// Throws unless `value` is finite and > 0.
void CheckPositive(double value, std::string_view field);

// Throws unless `value` is finite and >= 0.
void CheckNonNegative(double value, std::string_view field);

// Throws unless both coordinates are finite ("<field>.x", "<field>.y").
void CheckFinite(const Eigen::Vector2d& point, std::string_view field);

}  // namespace sng
