// Every parameter of the planner node in one place, with units and range checks.
//
// Config file format (sng_planner --config FILE): one `key = value` per line, `#` starts a comment,
// blank lines ignored, keys are the field names below. Unknown keys, unparsable values and values
// out of range are errors that name the key and the value. Keys not in the file keep the defaults.
#pragma once

#include <cstdint>
#include <string>

namespace sng {
namespace runtime {

struct PlannerParams {
  // ---- bus and channels
  std::string lcm_url;                              // LCM URL; empty = LCM's default
  std::string channel_ego_state = "EGO_STATE";      // in: ego_state_t
  std::string channel_route = "ROUTE";              // in: route_t
  std::string channel_image = "CAMERA_FRONT";       // in: image_t
  std::string channel_objects = "OBJECTS";          // in: object_list_t
  std::string channel_trajectory = "TRAJECTORY";    // out: trajectory_t
  std::string channel_sng = "SNG";                  // out: sng_t
  std::string channel_status = "PLANNER_STATUS";    // out: planner_status_t

  // ---- timing
  double rate_hz = 10.0;               // [Hz] planning rate, (0, 100] (trigger = timer)
  // "timer": a cycle every 1 / rate_hz; "ego_state": a cycle on every ego_state_t message
  // (after it is handled), for simulators that step the world and wait for the plan.
  std::string trigger = "timer";
  double max_ego_state_age_ms = 200.0;  // [ms] older ego state = stale, > 0
  double max_route_age_ms = 0.0;       // [ms] older route = stale; 0 = routes never go stale
  double max_image_age_ms = 300.0;     // [ms] older image = stale, > 0
  double max_objects_age_ms = 300.0;   // [ms] older object list = stale, > 0
  bool require_objects = true;         // plan only with a fresh object list (collision check)

  // ---- model
  std::string model_path = "models/sng_vla_tiny.pt";  // TorchScript file (--model overrides)
  // [-] intra-op threads, 1..64. 1: the tiny model is faster on one thread than on two, and two
  // spin-waiting threads stall for up to 0.8 s whenever another process shares the cores
  // (python/benchmarks/runtime_model_optimize.py); more pays off for the larger presets.
  int num_threads = 1;
  bool model_optimize = true;  // freeze + torch.jit.optimize_for_inference at load

  // ---- SNG
  double off_route_threshold_m = 5.0;  // [m] |lateral offset| beyond this = off route, > 0

  // ---- ego box and collision check (boxes predicted at constant velocity)
  double ego_length_m = 4.9;               // [m] (0, 30]
  double ego_width_m = 2.0;                // [m] (0, 5]
  double ego_rear_axle_to_center_m = 1.45;  // [m] rear axle -> box centre, along x
  double collision_margin_m = 0.2;         // [m] added to each side of the ego box, >= 0

  // ---- fallback braking along the model's path
  double comfortable_decel_mps2 = 3.0;  // [m/s^2] first choice, (0, emergency]
  double emergency_decel_mps2 = 8.0;    // [m/s^2] when comfortable braking still collides, <= 15
};

// Range-checks every field; throws std::invalid_argument naming the field and the value.
void ValidatePlannerParams(const PlannerParams& params);

// Applies `key = value` lines of `text` on top of `base`, then validates. `source` names the
// text in messages (a file name). Throws std::invalid_argument.
PlannerParams ParsePlannerParams(const std::string& text, const std::string& source,
                                 const PlannerParams& base = PlannerParams());

// Reads and parses a config file; throws std::invalid_argument (also when unreadable).
PlannerParams LoadPlannerParams(const std::string& path);

// The effective configuration in the config file format (round-trips through ParsePlannerParams).
std::string FormatPlannerParams(const PlannerParams& params);

}  // namespace runtime
}  // namespace sng
