// Fallback plans: braking along the path of a plan (the model's, the guard's, or straight ahead),
// and poses at given distances along a path (the guard's speed profile on its path).
#pragma once

#include <vector>

#include "runtime/planner_types.h"

namespace sng {
namespace runtime {

// Poses at `times` [s] of a vehicle that starts at the ego origin with speed `v0_mps` (< 0 is
// treated as 0) and brakes at `decel_mps2` (> 0) until it stops, following the polyline
// (0, 0, 0) -> path[0] -> path[1] ... by arc length; past the polyline's end it continues
// straight along the last heading. Yaw is interpolated between the polyline's vertices.
// Throws std::invalid_argument on non-finite input or decel <= 0.
std::vector<TimedPose> BrakeAlongPath(const std::vector<TimedPose>& path, double v0_mps,
                                      double decel_mps2, const std::vector<double>& times);

// Poses at `times` [s] at arc lengths `distances_m` (one per time, >= 0) along the polyline
// (0, 0, 0) -> path[0] -> path[1] ... (ego frame); past the polyline's end it continues straight
// along the last heading. Yaw is interpolated between the polyline's vertices. Throws
// std::invalid_argument on non-finite input or sizes that differ.
std::vector<TimedPose> PosesAlongPath(const std::vector<TimedPose>& path,
                                      const std::vector<double>& distances_m,
                                      const std::vector<double>& times);

// [m] distance covered at time t [s] from speed v0 braking at decel until standstill.
double BrakingDistance(double v0_mps, double decel_mps2, double t_s);

}  // namespace runtime
}  // namespace sng
