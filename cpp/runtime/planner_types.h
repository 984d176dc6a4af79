// Plain structs the planner step works on: what the converters make from LCM messages and what
// the step returns. No LCM, no torch.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "runtime/image_preprocess.h"

namespace sng {
class Route;  // sng_core
namespace runtime {

struct EgoState {
  int64_t utime = 0;      // [us]
  double x = 0, y = 0;    // [m] world frame, rear axle
  double yaw = 0;         // [rad] world frame, CCW from +x
  double vx = 0, vy = 0;  // [m/s] ego frame
  double ax = 0, ay = 0;  // [m/s^2] ego frame
  double yaw_rate = 0;    // [rad/s]
};

struct RouteInput {
  int64_t utime = 0;                   // [us]
  int64_t route_id = 0;                // [-]
  double destination_s = 0;            // [m]
  std::shared_ptr<const Route> route;  // built once when the message arrives
};

struct ObjectState {
  int64_t id = 0;
  int8_t object_class = 0;       // object_t.CLASS_*
  double x = 0, y = 0, yaw = 0;  // [m], [rad] world frame, box centre
  double length = 0, width = 0;  // [m]
  double height = 0;             // [m]
  double vx = 0, vy = 0;         // [m/s] world frame
};

struct ObjectList {
  int64_t utime = 0;  // [us]
  std::vector<ObjectState> objects;
};

// traffic_light_t.STATE_* values.
enum class LightState : int8_t { kUnknown = 0, kRed = 1, kYellow = 2, kGreen = 3 };

// One light's signal for one stop line (traffic_light_t): the line's centre, the direction of
// travel it controls and its length across that direction.
struct TrafficLight {
  int64_t id = 0;
  LightState state = LightState::kUnknown;
  double x = 0, y = 0;  // [m] world frame, centre of the stop line
  double yaw = 0;       // [rad] world frame direction of travel it controls
  double width = 0;     // [m] length of the stop line, > 0
};

struct TrafficLightList {
  int64_t utime = 0;  // [us]
  std::vector<TrafficLight> lights;
};

// One piece of the route (route_lanes_t): over [s0, s1) of route arc length, the centre of the
// same-direction lane on the left is left_offset_m (> 0) from the route centerline, the right
// one's right_offset_m (< 0); 0 = no such lane there.
struct RouteLanePiece {
  double s0 = 0, s1 = 0;                         // [m] route arc length
  double left_offset_m = 0, right_offset_m = 0;  // [m] left positive
};

struct RouteLanes {
  int64_t utime = 0;                   // [us]
  int64_t route_id = 0;                // [-] route_t.route_id these pieces belong to
  std::vector<RouteLanePiece> pieces;  // ordered by s0, not overlapping
};

// A red or yellow light as last seen, kept while recognition misses it (guard.h HoldMissedLights).
struct HeldLight {
  TrafficLight light;
  int64_t seen_utime = 0;  // [us] utime of the last list that had it (the lists' clock)
};

// The latest message of one input: either a converted value or the reason the last message was
// rejected, and when it arrived on the planner's clock.
template <typename T>
struct Latest {
  std::optional<T> value;      // last accepted message (empty when the last one was rejected)
  std::string error;           // why the last message was rejected; empty = accepted
  int64_t receive_utime = -1;  // [us] planner clock; -1 = never received
  bool received() const { return receive_utime >= 0; }
};

struct PlannerInputs {
  int64_t now_utime = 0;  // [us] planner clock at the start of the cycle
  Latest<EgoState> ego_state;
  Latest<RouteInput> route;
  Latest<RawImage> image;
  Latest<RawImage> image_front_narrow;  // read only when the model reads that camera
  Latest<ObjectList> objects;
  Latest<TrafficLightList> traffic_lights;  // optional: none, rejected or stale = no lights
  // optional: the guard passes a standing object only into a lane these name (for this route)
  Latest<RouteLanes> route_lanes;
};

// trajectory_t.STATUS_* values.
enum class PlanStatus : int32_t {
  kUnknown = 0,
  kOk = 1,
  kFallbackBrake = 2,
  kStaleInput = 3,
  kInvalidInput = 4,
  kNoRoute = 5,
  kOffRoute = 6,
  kModelError = 7,
};

// Who made the published plan (trajectory_t says it with its status and the first word of its
// reason: STATUS_OK = the model; STATUS_FALLBACK_BRAKE with "guard: ..." or "brake: ...").
enum class Driver : int32_t {
  kNone = 0,   // no plan to execute (valid = 0)
  kModel = 1,  // the model's plan passed the checks
  kGuard = 2,  // the guard's lane-keeping plan (guard.h)
  kBrake = 3,  // braking along the guard's path (guard on) or the model's (guard off)
};

// An object seen standing in the route's lane ahead (the pass rule): since when, and when it was
// last seen standing, on the object list's clock [us] (its utime).
struct StandingObject {
  int64_t id = 0;
  int64_t since_utime = 0;  // [us] object_list_t.utime when it was first seen standing
  int64_t seen_utime = 0;   // [us] object_list_t.utime when it was last seen standing
};

// The pass rule's path (guard.h): the guard's lateral offset target along the route, 0 before
// a0 and after b1, offset_m over [a1, b0], smoothstep ramps between; for object_id, on route
// route_id.
struct PassProfile {
  int64_t route_id = 0;
  int64_t object_id = 0;
  double a0 = 0, a1 = 0, b0 = 0,
         b1 = 0;        // [m] route arc length of the rear axle, a0 < a1 <= b0 < b1
  double offset_m = 0;  // [m] the lane's offset, left positive
  // [m] the target offset at route arc length s
  double At(double s) const {
    auto ramp = [](double u) { return u <= 0 ? 0.0 : u >= 1 ? 1.0 : u * u * (3.0 - 2.0 * u); };
    if (s <= b0) return offset_m * ramp((s - a0) / (a1 - a0));
    return offset_m * (1.0 - ramp((s - b0) / (b1 - b0)));
  }
};

// The model standing at a roundabout's entry (the ring-entry rule, PlannerParams::
// guard_ring_unstick_s): since when, on the ego state's clock [us], and whether the guard has
// taken over; it drives until the ego's nose is past the entry.
struct RingWait {
  int64_t route_id = 0;
  double entry_s = 0;       // [m] route arc length of the entry (ring_prediction.h Ring)
  int64_t since_utime = 0;  // [us] ego_state_t.utime when the model was first seen standing
  bool handed_over = false;
};

struct TimedPose {
  double x = 0, y = 0, yaw = 0;  // [m], [rad] ego frame at planning time
  double t = 0;                  // [s] after planning time
};

// What the step keeps from one cycle to the next.
struct PlannerState {
  int64_t route_id = 0;
  int64_t route_utime = 0;
  std::optional<double> last_s;        // [m] last localisation on that route (Localize's hint)
  std::vector<HeldLight> held_lights;  // red / yellow lights of earlier lists (light rule)
  // The object standing in the route's lane ahead (the pass rule, guard.h).
  std::optional<StandingObject> standing;
  // A pass under way (guard.h PassProfile, route arc length): the guard drives it to its end.
  std::optional<PassProfile> pass;
  // The model standing at a roundabout's entry, or the guard entering it for the model.
  std::optional<RingWait> ring_wait;
};

}  // namespace runtime
}  // namespace sng
