// The plan check: ego boxes along a plan against objects predicted at constant velocity (along
// a roundabout's ring for the cars on it), with the shared FCL code (sng_collision).
#pragma once

#include <optional>
#include <vector>

#include "runtime/planner_params.h"
#include "runtime/planner_types.h"

namespace sng {
namespace runtime {

struct Ring;  // ring_prediction.h

struct PlanCollision {
  int step = 0;             // index into the plan's poses
  size_t object_index = 0;  // index into ObjectList::objects
  double t = 0;             // [s] time of the pose
};

// First predicted collision of `poses` (ego frame of `origin`) with `objects`, each object moved
// at its constant world velocity from objects.utime to origin.utime + pose.t, or along `ring`
// when it circulates there (ring_prediction.h PredictObjectBoxes). The ego box is
// ego_length_m x ego_width_m (+ collision_margin_m each side), centred ego_rear_axle_to_center_m
// ahead of the rear axle. With collision_ignore_unavoidable, an object that does not touch the
// standing ego now but runs into it from behind later (its centre behind the rear axle at the
// last sample before the contact), no later than it meets the plan, is left out: a faster car
// from behind hits the ego whatever the ego does, so it says nothing against this plan, and
// braking for it would make it worse.
std::optional<PlanCollision> CheckPlanCollision(const std::vector<TimedPose>& poses,
                                                const EgoState& origin, const ObjectList& objects,
                                                const PlannerParams& params,
                                                const Ring* ring = nullptr);

}  // namespace runtime
}  // namespace sng
