// Objects on a roundabout's ring, predicted along the ring. A circulating car's constant-velocity
// line is a tangent: 10 m on, it is d^2 / 2r = 3.3 m outside a 15 m ring, across the entry road
// where the ego waits, while the car itself follows the ring past the entry. The plan check then
// sees collisions that cannot happen (a waiting ego "hit" by every passing car) and misses one
// that can (the car arriving at the entry the ego drives into). The ring is the route's own
// centerline from its roundabout entry to its exit maneuver, fitted with a circle.
#pragma once

#include <optional>
#include <vector>

#include "collision/collision.h"
#include "runtime/planner_params.h"
#include "runtime/planner_types.h"
#include "sng/route.h"

namespace sng {
namespace runtime {

struct Ring {
  double cx = 0, cy = 0;  // [m] world frame, centre
  double radius = 0;      // [m] of the route's centerline on the ring
  double entry_s = 0;     // [m] route arc length of the entry maneuver
  double exit_s = 0;      // [m] of the exit maneuver
};

// The circle through the points (least squares on x^2 + y^2 + D x + E y + F = 0, the algebraic
// fit); none for fewer than 3 points or (nearly) collinear ones. `max_residual` [m] gets the
// largest | |p - c| - r | when given.
std::optional<Ring> FitCircle(const std::vector<Eigen::Vector2d>& points,
                              double* max_residual = nullptr);

// The ring the route drives next: its first roundabout whose exit maneuver (tbt.h
// IsRoundaboutExit) lies ahead of s_ego and whose entry (Action::kEnterRoundabout) lies at most
// reach_m ahead, fitted to the route sampled every metre from entry to exit, less
// min(ring_end_trim_m, a quarter of the arc) at each end (the junction lanes onto and off it). None
// when there is no such roundabout, the arc is shorter than ring_min_arc_m, a point lies farther
// than ring_max_fit_residual_m from the circle or its radius exceeds ring_max_radius_m (the route
// is not on a ring there).
std::optional<Ring> RingAhead(const Route& route, double s_ego, double reach_m,
                              const PlannerParams& params);

// Whether `o` circulates on `ring`: its centre within ring_band_m of the ring's radius, moving at
// >= ring_min_speed_mps within ring_max_heading_rad of the ring's tangent (either direction).
bool Circulates(const ObjectState& o, const Ring& ring, const PlannerParams& params);

// Each object's boxes at the times `t_after_list` [s] after the list's utime: along the ring
// (constant speed and distance from the centre, the box turning with it) for an object that
// circulates, else at constant velocity. ring == nullptr: constant velocity for all. [object][t]
std::vector<std::vector<collision::Box2>> PredictObjectBoxes(
    const ObjectList& objects, const std::vector<double>& t_after_list, const Ring* ring,
    const PlannerParams& params);

}  // namespace runtime
}  // namespace sng
