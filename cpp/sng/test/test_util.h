#pragma once

// Route builders shared by the sng_core tests.

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "sng/route.h"

namespace sng::test {

// Straight line along +x from (0, 0), `length` metres, one point every `step` metres.
inline std::vector<Eigen::Vector2d> StraightPoints(double length, double step = 1.0) {
  std::vector<Eigen::Vector2d> pts;
  const int n = static_cast<int>(std::round(length / step));
  for (int i = 0; i <= n; ++i) pts.emplace_back(i * step, 0.0);
  return pts;
}

// Out along +x for `leg` metres, a half circle of `radius` to the left, back along -x: a U-turn
// (radius ~2 m) or a hairpin; the two legs are 2 * radius apart.
inline std::vector<Eigen::Vector2d> UTurnPoints(double leg, double radius, double step = 0.5) {
  std::vector<Eigen::Vector2d> pts;
  for (double x = 0.0; x < leg; x += step) pts.emplace_back(x, 0.0);
  const int arc = 32;
  for (int i = 0; i <= arc; ++i) {
    const double a = -M_PI / 2 + M_PI * i / arc;
    pts.emplace_back(leg + radius * std::cos(a), radius + radius * std::sin(a));
  }
  for (double x = leg - step; x >= 0.0; x -= step) pts.emplace_back(x, 2 * radius);
  return pts;
}

// Counter-clockwise circle of `radius` centred at (0, radius), starting at the origin heading
// +x, driven `laps` times (the route passes over itself every lap).
inline std::vector<Eigen::Vector2d> LoopPoints(double radius, int laps, int per_lap = 200) {
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i <= laps * per_lap; ++i) {
    const double a = -M_PI / 2 + 2 * M_PI * i / per_lap;
    pts.emplace_back(radius * std::cos(a), radius + radius * std::sin(a));
  }
  return pts;
}

}  // namespace sng::test
