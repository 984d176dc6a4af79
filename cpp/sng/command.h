#pragma once

// The NAVSIM driving command, derived from the route as NAVSIM does (docs/definitions.md,
// section 2).

#include "sng/maneuver.h"
#include "sng/pose2.h"
#include "sng/route.h"

namespace sng {

inline constexpr double kCommandLookaheadM = 20.0;  // [m] arc length ahead of s
inline constexpr double kCommandLateralM = 2.0;     // [m] |y| threshold for left / right
// [m] s this close to the route end counts as no route ahead
inline constexpr double kCommandEndToleranceM = 1e-6;

// The route point at arc length min(s + 20 m, length), in the ego frame: y >= 2 m -> kLeft,
// y <= -2 m -> kRight, otherwise kForward. No route ahead (s >= length - 1e-6 m, so rounding at
// the end does not flip it) -> kUnknown; a caller
// without a route uses kUnknown itself. Throws std::invalid_argument on non-finite ego or s.
Command DrivingCommand(const Route& route, const Pose2& ego, double s);

}  // namespace sng
