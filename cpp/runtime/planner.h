// The planner step: Plan(inputs, params, state, model) -> output. No LCM inside; the node
// (planner_node.h) converts messages to PlannerInputs, calls Plan and publishes the output.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "runtime/guard.h"
#include "runtime/model.h"
#include "runtime/planner_params.h"
#include "runtime/planner_types.h"
#include "sng/sng.h"

namespace sng {
namespace runtime {

struct StageTime {
  std::string name;  // "sng", "preprocess", "tokenize", "model", "collision"
  double ms = 0;     // [ms]
};

struct PlannerOutput {
  int64_t utime = 0;            // [us] planning time (inputs.now_utime)
  int64_t ego_state_utime = 0;  // [us] utime of the inputs used, 0 = none
  int64_t route_utime = 0;
  int64_t image_utime = 0;
  int64_t objects_utime = 0;

  bool valid = false;  // safe to execute
  PlanStatus status = PlanStatus::kUnknown;
  std::string reason;  // empty when kOk

  double origin_x = 0, origin_y = 0, origin_yaw = 0;  // [m], [rad] ego frame in the world
  std::vector<TimedPose> poses;  // ego frame; a stopping plan when !valid and the ego is known

  bool sng_valid = false;  // sng holds the SNG of this cycle
  Sng sng;

  Driver driver = Driver::kNone;               // who made `poses` (valid ones); kNone when !valid
  std::optional<int64_t> collision_object_id;  // the object the model plan would have hit
  std::optional<double> model_offset_m;        // [m] the model plan's largest offset from the route
                                               // centerline (guard on, model plan checked)
  std::optional<int64_t> guard_lead_object_id;  // the guard plan's lead at step 0 (kGuard)
  std::optional<LightStop> light_stop;  // the red / yellow light ahead (guard on, fresh lights)
  std::vector<StageTime> stages;
  // [ms] input ages at the start of the cycle, -1 = never received
  double ego_state_age_ms = -1, route_age_ms = -1, image_age_ms = -1, objects_age_ms = -1;
  double traffic_lights_age_ms = -1;

  PlannerState next_state;  // feed to the next cycle
};

// The first word of the reason of a plan made by the guard / by braking (Driver).
inline constexpr const char* kGuardReasonPrefix = "guard: ";
inline constexpr const char* kBrakeReasonPrefix = "brake: ";

// "model", "guard", "brake", "none".
const char* DriverName(Driver driver);

// [s] times of the output poses: 0.5, 1.0, ... (num_poses of them).
std::vector<double> PlanTimes(int num_poses);

// One planning cycle. `model` must outlive the call; Plan never throws on bad inputs (they give
// an invalid output with the reason), only on programming errors.
PlannerOutput Plan(const PlannerInputs& inputs, const PlannerParams& params,
                   const PlannerState& state, TrajectoryModel* model);

}  // namespace runtime
}  // namespace sng
