// Every parameter of the planner node in one place, with units and range checks.
//
// Config file format (sng_planner --config FILE): one `key = value` per line, `#` starts a comment,
// blank lines ignored, keys are the field names below. Unknown keys, unparsable values and values
// out of range are errors that name the key and the value. Keys not in the file keep the defaults.
#pragma once

#include <cstdint>
#include <string>

#include "vehicle/vehicle.h"

namespace sng {
namespace runtime {

struct PlannerParams {
  // ---- bus and channels
  // LCM URL; empty = $LCM_DEFAULT_URL, else LCM's default udpm://239.255.76.67:7667?ttl=0
  std::string lcm_url;
  // [bytes] kernel UDP receive buffer asked for on a udpm URL that does not set recv_buf_size
  // itself (LCM's recv_buf_size option); 0 = the OS default (net.core.rmem_default, often
  // 212,992). The kernel grants at most 2 x net.core.rmem_max: 8 MiB needs rmem_max >= 4 MiB
  // (README.md, "Transport"). [0, 1 GiB]
  int lcm_recv_buf_bytes = 8 * 1024 * 1024;
  // [messages] LCM's receive queue per input channel (Subscription::setQueueCapacity): messages
  // that arrive while it is full are dropped. The node keeps only the latest of each input, and
  // this bounds what a flood can hold: 4 x max_image_bytes for the camera. [1, 1000]
  int lcm_queue_capacity = 4;
  std::string channel_ego_state = "EGO_STATE";  // in: ego_state_t
  std::string channel_route = "ROUTE";          // in: route_t
  std::string channel_image = "CAMERA_FRONT";   // in: image_t
  // in: image_t, the narrow front camera; subscribed and required only by a model that reads it
  std::string channel_image_front_narrow = "CAMERA_FRONT_NARROW";
  std::string channel_objects = "OBJECTS";  // in: object_list_t
  // in: traffic_light_list_t (optional: the guard's light rule reads it when it is fresh)
  std::string channel_traffic_lights = "TRAFFIC_LIGHTS";
  // in: route_lanes_t (optional: the guard's pass rule passes only into a lane it names)
  std::string channel_route_lanes = "ROUTE_LANES";
  std::string channel_trajectory = "TRAJECTORY";  // out: trajectory_t
  std::string channel_sng = "SNG";                // out: sng_t
  std::string channel_status = "PLANNER_STATUS";  // out: planner_status_t

  // ---- timing
  double rate_hz = 10.0;  // [Hz] planning rate, (0, 100] (trigger = timer)
  // "timer": a cycle every 1 / rate_hz; "ego_state": a cycle on every ego_state_t message
  // (after it is handled), for simulators that step the world and wait for the plan.
  std::string trigger = "timer";
  double max_ego_state_age_ms = 200.0;  // [ms] older ego state = stale, > 0
  double max_route_age_ms = 0.0;        // [ms] older route = stale; 0 = routes never go stale
  double max_image_age_ms = 300.0;      // [ms] older image = stale, > 0
  double max_objects_age_ms = 300.0;    // [ms] older object list = stale, > 0
  bool require_objects = true;          // plan only with a fresh object list (collision check)
  // [ms] an older traffic-light list (or none, or a rejected one) = no light information, > 0
  double max_traffic_lights_age_ms = 300.0;

  // ---- model
  std::string model_path = "models/sng_vla_tiny.pt";  // TorchScript file (--model overrides)
  // [-] intra-op threads, 1..64. 1: the tiny model is faster on one thread than on two, and two
  // spin-waiting threads stall for up to 0.8 s whenever another process shares the cores
  // (python/benchmarks/runtime_model_optimize.py); more pays off for the larger presets.
  int num_threads = 1;
  bool model_optimize = true;  // freeze + torch.jit.optimize_for_inference at load

  // ---- explanation channel (explainer.h): a QA-capable model (exported with model.qa) answers
  // one SNG-QA question about a cycle's inputs; published as explanation_t
  // [Hz] explanations per second, [0, 100]; 0 = off. Live, a worker thread generates them (a
  // cycle is explained when the worker is free), so the trajectory cycle does not wait.
  double explain_rate_hz = 0.0;
  std::string explain_question = "decision";  // SNG-QA question type (metadata.json qa.prompts)
  int explain_max_tokens = 64;                // [-] answer token budget, [1, 4096]
  std::string channel_explanation = "PLANNER_EXPLANATION";  // out: explanation_t

  // ---- SNG
  double off_route_threshold_m = 5.0;  // [m] |lateral offset| beyond this = off route, > 0

  // ---- ego box and collision check (boxes predicted at constant velocity); defaults: the
  // project's one vehicle (vehicle/vehicle.h), which the world simulates and the scorer scores
  double ego_length_m = vehicle::kEgoVehicle.length_m;  // [m] (0, 30]
  double ego_width_m = vehicle::kEgoVehicle.width_m;    // [m] (0, 5]
  // [m] rear axle -> box centre, along x
  double ego_rear_axle_to_center_m = vehicle::kEgoVehicle.rear_axle_to_center_m();
  double collision_margin_m = 0.2;  // [m] added to each side of the ego box, >= 0
  // an object that runs into the standing ego from behind (free now, touching it later, no
  // later than it meets the plan) rejects no plan: braking cannot avoid it (collision_check.h)
  bool collision_ignore_unavoidable = true;
  // Cars on a roundabout's ring are predicted along it, not on their tangent
  // (ring_prediction.h), until the ego's nose is 2 m past its entry: the ring is the route's
  // centerline from its entry to its exit maneuver, fitted with a circle, for the next
  // roundabout whose entry is within ring_reach_m.
  bool ring_prediction = true;
  double ring_reach_m = 80.0;            // [m] (0, 1000]
  double ring_min_arc_m = 5.0;           // [m] shortest route arc on the ring fitted, [0, 1000]
  double ring_end_trim_m = 6.0;          // [m] left out of the fit at each end, [0, 100]
  double ring_max_fit_residual_m = 1.0;  // [m] farthest route point from the circle, (0, 50]
  double ring_max_radius_m = 60.0;       // [m] a wider circle is a bend, not a ring, (0, 1000]
  // [m] an object's centre this close to the ring (an inner lane's too), (0, 20]
  double ring_band_m = 4.0;
  double ring_min_speed_mps = 1.0;    // [m/s] slower is predicted standing, [0, 70]
  double ring_max_heading_rad = 0.6;  // [rad] velocity vs the ring's tangent, (0, 1.5708]

  // ---- input limits, checked on the encoded message before it is decoded (wire_check.h)
  // and on the decoded values (converters.h). Defaults fit the largest inputs the project
  // makes with room to spare; the receive buffer above holds the largest of them.
  int max_route_points = 100000;          // [-] route_t.num_points (1.6 MB), [2, 10,000,000]
  int max_route_maneuvers = 10000;        // [-] route_t.num_maneuvers, [0, 1,000,000]
  int max_objects = 2000;                 // [-] object_list_t.num_objects, [0, 1,000,000]
  int max_traffic_lights = 500;           // [-] traffic_light_list_t.num_lights, [0, 1,000,000]
  int max_route_lanes = 10000;            // [-] route_lanes_t.num_pieces, [0, 1,000,000]
  int max_image_bytes = 4 * 1024 * 1024;  // [bytes] image_t.size, [1, 1 GiB]
  // [px] width x height of an image (declared, and in a JPEG / PNG header, checked before the
  // decode allocates it), [1, 268,435,456]
  int max_image_pixels = 4096 * 2048;
  double max_abs_coordinate_m = 1e7;     // [m] |x|, |y| of ego, route points and objects, and
                                         // |s| of maneuvers and destination, (0, 1e9]
  double max_abs_speed_mps = 100.0;      // [m/s] |vx|, |vy| of ego and objects, (0, 1000]
  double max_abs_accel_mps2 = 100.0;     // [m/s^2] |ax|, |ay| of the ego, (0, 1000]
  double max_abs_yaw_rate_radps = 10.0;  // [rad/s] |yaw_rate| of the ego, (0, 1000]
  double max_object_size_m = 100.0;      // [m] object length, width, height, (0, 1000]
                                         // and traffic_light_t.width

  // ---- the model's plan, smoothed before the checks (features/plan_smoothing.h: a degree-4
  // polynomial in time from the ego's velocity; kept as it is when the fit would move a pose
  // farther than smooth_max_deviation_m [m], (0, 10])
  bool smooth_model_plan = true;
  double smooth_max_deviation_m = 0.5;

  // ---- fallback braking along the model's path (guard off) or the guard's path (guard on)
  double comfortable_decel_mps2 = 3.0;  // [m/s^2] first choice, (0, emergency]
  double emergency_decel_mps2 = 8.0;    // [m/s^2] when comfortable braking still collides, <= 15

  // ---- the guard (guard.h): when the model's plan collides or leaves the route corridor, a
  // lane-keeping plan along the route centerline with an IDM speed profile drives; braking only
  // when that plan collides too. Off: the model's plan or braking along it (the model alone).
  bool guard_enabled = true;
  // [m] a model pose farther than this from the route centerline leaves the corridor, (0, 50].
  // 1.0: a 2 m wide ego 1 m off the centre of a 3.2 m lane is 0.4 m past its edge (off the road
  // where it has one lane). Where the route curves, a pose may in addition be as far off as the
  // route's chords of the model's navigation path spacing pass from it on that side (guard.h
  // CheckCorridor: 1.22 m inside a 10 m radius turn for 10 m chords; nothing outside a curve).
  // The route is lane-level (a lane change it needs is on it): a model plan in another lane (an
  // overtaking) leaves it; the guard's pass rule below passes with route_lanes_t.
  double guard_corridor_m = 1.0;
  // the chord allowance above (false: the fixed guard_corridor_m everywhere)
  bool guard_corridor_chords = true;
  // never farther along than the model's plan at any time (the model sees lights and signs in
  // the camera; the node has no other input for them); false: the IDM alone
  bool guard_follow_model_speed = true;
  double guard_max_speed_mps = 13.89;  // [m/s] IDM desired speed on a straight road, (0, 70]
  // [m/s^2] curves ahead cap the desired speed at sqrt(a / curvature), (0, 10]
  double guard_max_lateral_accel_mps2 = 2.0;
  // [m/s^2] ... reached from the current speed at this deceleration at most, (0, 10]
  double guard_curve_decel_mps2 = 1.0;
  // [m] an object is in the corridor when its centre is within (ego width + its width across the
  // route) / 2 + this of the centerline, [0, 5]
  double guard_lead_margin_m = 0.3;
  // [m], [s] the plan returns from the ego's lateral offset to the centerline within
  // max(guard_return_min_m, guard_return_time_s x speed) of arc length, (0, 500], (0, 30]
  double guard_return_min_m = 8.0;
  double guard_return_time_s = 2.0;
  // [m] the ego's nose stops this far before the route's destination, [0, 100]
  double guard_stop_margin_m = 1.0;
  // IDM (Treiber et al. 2000; cpp/pdm/idm.h) of the guard's speed profile, stepped every 0.1 s
  double guard_idm_min_gap_m = 2.0;           // [m] s0, [0, 50]
  double guard_idm_time_headway_s = 1.5;      // [s] T, [0, 10]
  double guard_idm_max_accel_mps2 = 1.5;      // [m/s^2] a, (0, 10]
  double guard_idm_comfort_decel_mps2 = 3.0;  // [m/s^2] b, (0, 10]
  double guard_idm_exponent = 4.0;            // [-] delta, (0, 20]
  // ---- the guard's light rule (light_rule.h): a red light whose stop line crosses the route
  // ahead (a yellow one only while the ego can still stop before it at
  // guard_yellow_stop_decel_mps2) and that the model's plan passes: the guard drives and stops
  // guard_stop_margin_m before the line. Needs guard_enabled and a fresh traffic-light list.
  bool guard_lights = true;
  // [m/s^2] a yellow light applies only when the ego's nose can stop guard_stop_margin_m before
  // its line at this deceleration, (0, 10]. 3.0: a comfortable stop (the IDM's b above)
  double guard_yellow_stop_decel_mps2 = 3.0;
  // [m] a stop line crosses the route when the route centerline passes within half its width +
  // this of its centre, [0, 10]
  double guard_light_lateral_margin_m = 0.5;
  // [rad] ... and the route's direction there is within this of the light's yaw, (0, pi]
  // (0.79 = 45 deg: the opposite lane's and the crossing road's lights do not apply)
  double guard_light_max_heading_rad = 0.79;
  // [ms] a red or yellow light missing from a later list (a missed recognition: occluded, one
  // bad frame) is kept this long after the last list that had it, [0, 10000]; a list that
  // shows it in another state replaces it at once. 0: every list stands alone
  double guard_light_hold_ms = 1000.0;
  // ---- the guard's pass rule (guard.h PlanPass, docs/guard.md "Passing a standing object"): an
  // object that has stood in the route's lane ahead for guard_pass_wait_s, where route_lanes_t
  // names a same-direction lane on the left from the ego to past it and that lane is free, is
  // passed by the guard in that lane (a broken-down car; a queue stands in both lanes, a light
  // or a junction ahead of it stops the rule). Needs guard_enabled and a route_lanes_t of the
  // route.
  bool guard_pass = true;
  double guard_pass_wait_s = 2.0;         // [s] the object stands this long first, [0, 600]
  double guard_pass_max_speed_mps = 1.0;  // [m/s] standing: slower than this, (0, 5]
  // [s] a standing object missed or seen moving for up to this long keeps its wait, [0, 60]
  // (a missed detection, a noisy velocity: realistic input noise has 0.3 m/s and 5 % missed)
  double guard_pass_hold_s = 1.0;
  // [m] the rule looks at the first object in the corridor this far ahead of the nose, (0, 200]
  double guard_pass_range_m = 40.0;
  double guard_pass_shift_m = 20.0;  // [m] lane change length, each way, (0, 200]
  // [m] until the pass starts, the guard waits with its nose this far behind the object (the
  // lane change needs the room), unless it is already closer, [0, 100]
  double guard_pass_standoff_m = 15.0;
  double guard_pass_clearance_m = 2.0;  // [m] past the object before and after, [0, 50]
  // [m] the lane on the left must be free from this far behind the ego, [0, 500]
  double guard_pass_clear_behind_m = 40.0;
  double guard_pass_speed_mps = 6.0;  // [m/s] IDM desired speed while passing, (0, 70]
  // [m] no pass when another object stands in the route's lane from the object to this far past
  // the pass's end: it is the tail of a queue (at a light beyond the window, a jam), [0, 500]
  double guard_pass_queue_gap_m = 30.0;
  // A model that stands at a roundabout's entry this long (its plan moves < 1 m in the horizon,
  // the ego slower than 0.5 m/s, the nose within 15 m before the entry; on the ego state's
  // clock) hands over to the guard, which enters when its plan passes the check with the ring's
  // cars predicted along the ring: a gap. [s] [0, 600], 0 = never.
  double guard_ring_unstick_s = 5.0;
};

// [m] rear axle -> front bumper (the nose) along the ego's heading.
inline double RearAxleToNoseM(const PlannerParams& p) {
  return p.ego_rear_axle_to_center_m + 0.5 * p.ego_length_m;
}

// Range-checks every field; throws std::invalid_argument naming the field and the value.
void ValidatePlannerParams(const PlannerParams& params);

// Applies `key = value` lines of `text` on top of `base`, then validates. `source` names the
// text in messages (a file name). Throws std::invalid_argument.
PlannerParams ParsePlannerParams(const std::string& text, const std::string& source,
                                 const PlannerParams& base = PlannerParams());

// Reads and parses a config file; throws std::invalid_argument (also when unreadable).
PlannerParams LoadPlannerParams(const std::string& path);

// The LCM URL the node opens: params.lcm_url (or $LCM_DEFAULT_URL, or LCM's default), with
// recv_buf_size=lcm_recv_buf_bytes added to a udpm URL that does not set it.
std::string EffectiveLcmUrl(const PlannerParams& params);

// The effective configuration in the config file format (round-trips through ParsePlannerParams).
std::string FormatPlannerParams(const PlannerParams& params);

}  // namespace runtime
}  // namespace sng
