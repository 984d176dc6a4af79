// The rule guard behind the model: model + rule guard as in nuPlan's PDM-Hybrid (Dauner et al.
// 2023: a learned planner and the rule-based PDM-Closed, IDM along the route centerline). The
// model's plan drives while it passes the checks; when it would collide or leave the route
// corridor, a lane-keeping plan along the route centerline drives, with an IDM speed profile
// that follows (or stops behind) the first object ahead in the corridor and moves on when it
// clears. The guard is never farther along than the model's plan at any time (with
// guard_follow_model_speed): the model sees signs in the camera, for which the node has no other
// input, so a model that slows for one keeps the guard slow too. The light rule (FirstLightStop,
// PlanPassesStopLine): a red light (or a yellow one the ego can still stop for) whose stop line
// crosses the route ahead makes the guard drive when the model's plan passes the line, and the
// guard's plan stops before it whenever the guard drives. The pass rule (DecidePass in
// planner.cc, with the functions at the end): an object standing in the route's lane ahead is
// passed in the same-direction lane on the left that route_lanes_t names (docs/guard.md).
// Pure functions on the planner's structs: no I/O, no LCM. Planner::Plan calls them.
#pragma once

#include <optional>
#include <vector>

#include "runtime/planner_params.h"
#include "runtime/planner_types.h"

namespace sng {
namespace runtime {

// The route centerline around the ego, resampled every kStepM from kBehindM behind the ego's
// arc length to `ahead_m` past it: what the corridor check and the guard plan work on.
struct RouteWindow {
  static constexpr double kStepM = 1.0;     // [m] spacing of the samples
  static constexpr double kBehindM = 10.0;  // [m] centerline kept behind the ego
  double s_ego = 0;                         // [m] ego's arc length on the route
  double s_first = 0;                       // [m] route arc length of points[0]
  std::vector<double> x, y, yaw;            // world frame [m], [m], tangent [rad]
  double ahead_m() const;                   // [m] centerline past s_ego (>= 0)
};

// `s_ego` [m] the ego's arc length (Localize); `ahead_m` > 0; `behind_m` >= 0 [m] of centerline
// kept behind the ego. Throws std::invalid_argument on non-finite s_ego, ahead_m <= 0 or a
// negative behind_m.
RouteWindow MakeRouteWindow(const Route& route, double s_ego, double ahead_m,
                            double behind_m = RouteWindow::kBehindM);

// [m] centerline the guard needs past the ego: 4 s at the larger of the ego's speed and
// guard_max_speed_mps, plus 40 m (an IDM gap, the return to the centerline, a lead's length).
double GuardReachM(double speed_mps, const PlannerParams& params, double horizon_s);

struct CorridorCheck {
  double max_offset_m = 0;  // [m] largest |lateral offset| of a pose from the centerline
  int pose = -1;            // the pose farthest past its allowed offset, -1 for an empty plan
  double offset_m = 0;      // [m] |lateral offset| of that pose
  double allowed_m = 0;     // [m] its allowed offset: guard_corridor_m + its chord allowance
  bool leaves = false;      // some pose's offset > its allowed offset (NaN leaves)
};

// [m] sagitta of the chord of an arc `chord_m` [m] long (arc length, as the navigation path's
// points are spaced) of curvature `curvature_per_m` [1/m]: (1 - cos(kappa c / 2)) / kappa, about
// kappa c^2 / 8; twice the radius for an arc of a full turn or more. 0 for a straight line or
// chord_m <= 0.
double ChordSagittaM(double curvature_per_m, double chord_m);

// Lateral offsets of `poses` (ego frame of `ego`) from the window's centerline. A pose leaves
// the corridor when its offset exceeds guard_corridor_m plus its chord allowance: how far the
// model's chord of the centerline that contains the pose's projection passes from the
// centerline there, on the pose's side (on an arc at most ChordSagittaM(kappa, chord_m), inside
// the curve only). chord_m is the model's navigation path spacing: the model sees the route as
// points every chord_m of arc length from the ego's (path_spacing_m, 10 m for the shipped
// model), and a plan along those chords cuts a 10 m radius turn by up to 1.22 m; a plan wide
// of a curve, or farther inside than the chords, still leaves. chord_m <= 0: no allowance.
// The ego's own lateral offset `ego_offset_m` [m] (Localize's sign, left positive): a pose on
// its side may be as far off as the guard's path back from it (PlanGuard: smoothstep to the
// centerline within max(guard_return_min_m, guard_return_time_s x speed)), when that is more
// than its chord allowance: a plan that returns as fast as the guard would is the model's.
CorridorCheck CheckCorridor(const std::vector<TimedPose>& poses, const EgoState& ego,
                            const RouteWindow& window, const PlannerParams& params,
                            double chord_m = 0.0, double ego_offset_m = 0.0);

struct GuardPlan {
  std::vector<TimedPose> poses;           // ego frame, at the given times
  double desired_speed_mps = 0;           // [m/s] IDM v0: the speed cap, curves ahead
  std::optional<int64_t> lead_object_id;  // nearest object ahead in the corridor at step 0
  double lead_gap_m = 0;                  // [m] its rear minus the ego's nose at step 0
  double stop_ahead_m = 0;  // [m] nose to the stop (destination or stop line; inf: none)
};

// The lane-keeping plan: a path from the ego (its lateral offset `lateral_offset_m` from the
// centerline, Localize's sign: left positive) back to the centerline within
// max(guard_return_min_m, guard_return_time_s x speed), and along it; its speed profile the IDM
// (pdm::IdmRollout, guard_idm_*, braking at most emergency_decel_mps2) from the ego's speed
// towards the desired speed, with every
// object moved at constant velocity (from objects.utime, as CheckPlanCollision does) and
// projected on the centerline at each 0.1 s step as a possible lead (in the corridor: centre
// within (ego width + its extent across the route) / 2 + guard_lead_margin_m), stopping
// guard_stop_margin_m before `destination_s` [m] (route arc length: the route's destination, or
// a red light's stop line, LightStop::s, when that is nearer). `max_distance_m` (empty,
// or one per time): the arc length at each time is at most this (the model's progress), and at
// least what braking at emergency_decel_mps2 covers. Never reverses. Finite for finite inputs;
// throws std::invalid_argument on non-finite ones or a max_distance_m of another size.
// With `pass` (the pass rule, below) the path and the corridor follow the pass profile's
// offset instead of the centerline: the path from the ego's offset to pass->At(s) (within the
// same return length), objects in the corridor around pass->At(s), the desired speed at most
// guard_pass_speed_mps.
GuardPlan PlanGuard(const RouteWindow& window, double lateral_offset_m, double destination_s,
                    const EgoState& ego, const ObjectList& objects, const PlannerParams& params,
                    const std::vector<double>& times,
                    const std::vector<double>& max_distance_m = {},
                    const PassProfile* pass = nullptr);

// ---- the pass rule (docs/guard.md, "Passing a standing object")

// The first object in the route corridor ahead of the ego's nose (moved at constant velocity
// to ego.utime; its centre within (ego width + its extent across the route) / 2 +
// guard_lead_margin_m of the centerline, its front past the nose), within `range_m` [m] of the
// nose.
struct ObjectAhead {
  int64_t id = 0;
  size_t index = 0;                // into ObjectList::objects
  double s_rear = 0, s_front = 0;  // [m] route arc length of its extent along the route
  double speed_mps = 0;            // [m/s] its velocity along the route
  double gap_m = 0;                // [m] from the ego's nose to its rear, >= 0
};
std::optional<ObjectAhead> FirstObjectAhead(const RouteWindow& window, const ObjectList& objects,
                                            const EgoState& ego, const PlannerParams& params,
                                            double range_m);

// [m] the offset of the same-direction lane on the left where the pieces of `lanes` name one
// over all of [s_a, s_b] (the smallest there), else 0 (a gap, a piece without one, or none).
double LeftLaneAlong(const RouteLanes& lanes, double s_a, double s_b);

// The pass of `ahead` into the lane at `offset_m`, for route `route_id`: full offset from
// guard_pass_clearance_m before its rear (the ego's nose there) to guard_pass_clearance_m past
// its front (the ego's rear there), guard_pass_shift_m of lane change before and after; the
// lane change towards it starts no earlier than `s_ego` (the rear axle's arc length).
PassProfile MakePassProfile(const ObjectAhead& ahead, double s_ego, double offset_m,
                            int64_t route_id, const PlannerParams& params);

// Whether the pass's lane is free: no object but `except_id` (moved at constant velocity, every
// 0.5 s up to `horizon_s` [s]) has its centre within (ego width + its extent across the route)
// / 2 + guard_lead_margin_m of the lane's centre (pass.offset_m from the centerline) between
// guard_pass_clear_behind_m behind the ego (`window` must reach that far back) and pass.b1;
// behind the ego, objects heading more than 45 deg across the route (crossing it at a junction
// the ego has passed) are not in the lane.
bool PassLaneFree(const RouteWindow& window, const ObjectList& objects, const EgoState& ego,
                  const PassProfile& pass, int64_t except_id, const PlannerParams& params,
                  double horizon_s);

// A red or yellow light whose stop line crosses the route ahead (docs/guard.md, "Traffic lights").
struct LightStop {
  int64_t light_id = 0;
  LightState state = LightState::kUnknown;
  double s = 0;        // [m] route arc length where the stop line crosses the centerline
  double ahead_m = 0;  // [m] from the ego's nose (s_ego + axle-to-nose) to the line
};

// The nearest light of `lights` whose stop line crosses the window's centerline ahead of the
// ego's nose: its centre projects onto the centerline strictly inside the window, within half
// its width + guard_light_lateral_margin_m of it, and its yaw is within
// guard_light_max_heading_rad of the centerline's direction there. Red always; yellow only when
// the nose can stop guard_stop_margin_m before the line from `speed_mps` at
// guard_yellow_stop_decel_mps2 (v^2 / 2a <= ahead_m - margin); green and unknown never.
// Lights with non-finite fields are skipped. Empty when none applies.
std::optional<LightStop> FirstLightStop(const RouteWindow& window, const TrafficLightList& lights,
                                        double speed_mps, const PlannerParams& params);

// The lights the rule uses: the lights of `fresh` (a list received at `fresh_utime` [us]) and
// every red or yellow light of `held` that `fresh` lacks (by id) and that was seen at most
// `hold_ms` [ms] before or after `now_utime` [us] (a missed recognition does not lift a red
// light; a list that came late holds it too). The planner passes the lists' own utime for both
// times: the hold lasts guard_light_hold_ms of the perception's clock.
// `*next` (may alias nothing else) gets what to hold for the next cycle: the red and yellow
// lights of `fresh` (seen at fresh_utime) and the held ones kept. hold_ms <= 0: `fresh` alone.
TrafficLightList HoldMissedLights(const TrafficLightList& fresh, int64_t fresh_utime,
                                  const std::vector<HeldLight>& held, int64_t now_utime,
                                  double hold_ms, std::vector<HeldLight>* next);

// Whether the nose of some pose of `poses` (ego frame of `ego`: rear axle + axle-to-nose along
// its yaw) projects onto the window's centerline past route arc length `s` [m]. False for an
// empty plan; true for a non-finite pose (it cannot be shown to stop).
bool PlanPassesStopLine(const std::vector<TimedPose>& poses, const EgoState& ego,
                        const RouteWindow& window, double s, const PlannerParams& params);

// [m] distance travelled along `poses` (ego frame, from the origin) at each pose.
std::vector<double> PathProgress(const std::vector<TimedPose>& poses);

}  // namespace runtime
}  // namespace sng
