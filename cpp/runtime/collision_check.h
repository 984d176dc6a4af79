// The plan check: ego boxes along a plan against objects predicted at constant velocity, with
// the shared FCL code (sng_collision).
#pragma once

#include <optional>
#include <vector>

#include "runtime/planner_params.h"
#include "runtime/planner_types.h"

namespace sng {
namespace runtime {

struct PlanCollision {
  int step = 0;             // index into the plan's poses
  size_t object_index = 0;  // index into ObjectList::objects
  double t = 0;             // [s] time of the pose
};

// First predicted collision of `poses` (ego frame of `origin`) with `objects`, each object moved
// at its constant world velocity from objects.utime to origin.utime + pose.t. The ego box is
// ego_length_m x ego_width_m (+ collision_margin_m each side), centred ego_rear_axle_to_center_m
// ahead of the rear axle.
std::optional<PlanCollision> CheckPlanCollision(const std::vector<TimedPose>& poses,
                                                const EgoState& origin,
                                                const ObjectList& objects,
                                                const PlannerParams& params);

}  // namespace runtime
}  // namespace sng
