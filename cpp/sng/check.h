#pragma once

// Input checks shared by the SNG core: each throws std::invalid_argument naming the field and the
// offending value, so that a caller (a node, a dataset script) can log one clear line.

#include <string>

#include <Eigen/Core>

namespace sng {

// "%.9g" of a double ("nan", "inf" and "-inf" included).
std::string FormatDouble(double value);

// Throws unless `value` is finite.
void CheckFinite(double value, const std::string& field);

// Throws unless `value` is finite and > 0.
void CheckPositive(double value, const std::string& field);

// Throws unless `value` is finite and >= 0.
void CheckNonNegative(double value, const std::string& field);

// Throws unless both coordinates are finite ("<field>.x", "<field>.y").
void CheckFinite(const Eigen::Vector2d& point, const std::string& field);

}  // namespace sng
