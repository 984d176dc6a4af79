#pragma once

// The navigation path: the route centerline ahead of the ego, resampled in the ego frame.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sng/pose2.h"
#include "sng/route.h"

namespace sng {

// [m] a path point this close past the route end still counts as a route point (rounding).
inline constexpr double kPathEndToleranceM = 1e-9;

struct NavigationPath {
  std::vector<Eigen::Vector2d> points;  // [m] ego frame (x forward, y left)
  std::vector<uint8_t> mask;            // 1 = a route point, 0 = padding past the route end
  double spacing_m = 0.0;               // [m] arc-length spacing of the points
};

// Points at arc lengths s + i * spacing_m, i = 1..num_points (s clamped to [0, length]), moved
// into the ego frame. Points past the route end (by more than kPathEndToleranceM) are padding:
// they repeat the route's last point and have mask 0. Throws std::invalid_argument on non-finite
// ego or s, num_points outside [1, kMaxPathPoints] or spacing_m not finite and > 0.
NavigationPath ComputeNavigationPath(const Route& route, const Pose2& ego, double s, int num_points,
                                     double spacing_m);

// The same sampling in the world frame, for callers that transform themselves (no checks).
void SampleRouteAhead(const Route& route, double s, int num_points, double spacing_m,
                      std::vector<Eigen::Vector2d>* world_points, std::vector<uint8_t>* mask);

}  // namespace sng
