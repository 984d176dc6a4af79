#pragma once

// Localisation of the ego on the route: arc length, lateral offset, heading error.

#include <optional>

#include "sng/pose2.h"
#include "sng/route.h"
#include "sng/sng_params.h"

namespace sng {

struct Localization {
  double s = 0.0;               // [m] arc length of the closest route point, in [0, length]
  double lateral_offset = 0.0;  // [m] signed distance ego - closest route point, left positive
  double heading_error = 0.0;   // [rad] ego yaw - segment yaw, wrapped to [-pi, pi)
  bool off_route = false;       // |lateral_offset| > params.off_route_threshold_m
};

// Projects `ego` onto the route (README "Localisation"). The best segment minimises
//   cost = distance(ego, segment) + params.heading_weight_m_per_rad * |heading error|.
// Without `s_hint` all segments are searched (global best; a candidate must be cheaper by 1e-6 m
// to win, so near-ties where the route passes over itself go to the smaller s). With
// `s_hint` (the previous s) only segments overlapping [s_hint - search_back_m,
// s_hint + search_ahead_m] are searched, so the result cannot jump to another pass of a loop,
// U-turn or hairpin; only if that best is off-route does a global search run, and its result is
// taken when it is cheaper. Throws std::invalid_argument on non-finite ego fields ("ego.yaw"), a
// non-finite s_hint ("s_hint") or bad params.
// The global search runs over the route's SegmentGrid (rings of cells around the ego, stopped
// once no farther cell can hold a cheaper segment) and gives the same result as
// LocalizeExhaustive.
Localization Localize(const Route& route, const Pose2& ego, std::optional<double> s_hint,
                      const SngParams& params);

// The global best by visiting every segment: the reference for tests and the benchmark baseline.
Localization LocalizeExhaustive(const Route& route, const Pose2& ego, const SngParams& params);

}  // namespace sng
