#include "runtime/collision_check.h"

#include <algorithm>
#include <cmath>

#include "collision/collision.h"
#include "runtime/ring_prediction.h"

namespace sng {
namespace runtime {

std::optional<PlanCollision> CheckPlanCollision(const std::vector<TimedPose>& poses,
                                                const EgoState& origin, const ObjectList& objects,
                                                const PlannerParams& params, const Ring* ring) {
  if (poses.empty() || objects.objects.empty()) return std::nullopt;
  const double c = std::cos(origin.yaw), s = std::sin(origin.yaw);
  const double length = params.ego_length_m + 2.0 * params.collision_margin_m;
  const double width = params.ego_width_m + 2.0 * params.collision_margin_m;
  std::vector<collision::Box2> ego;
  ego.reserve(poses.size());
  for (const TimedPose& p : poses) {
    const double yaw = origin.yaw + p.yaw;
    const double cx = p.x + params.ego_rear_axle_to_center_m * std::cos(p.yaw);
    const double cy = p.y + params.ego_rear_axle_to_center_m * std::sin(p.yaw);
    ego.push_back(collision::Box2{origin.x + c * cx - s * cy, origin.y + s * cx + c * cy, yaw,
                                  length, width});
  }
  // Objects move from their own timestamp; a list newer than the ego state moves back.
  // Clamped to the allowed object age, so a list on a skewed clock cannot fling boxes away.
  const double max_dt = params.max_objects_age_ms * 1e-3;
  const double dt0 =
      std::clamp(static_cast<double>(origin.utime - objects.utime) * 1e-6, -max_dt, max_dt);
  // Predicted at constant velocity, or along the ring for a car circulating on it
  // (ring_prediction.h); one step more in front: now.
  std::vector<double> t_after_list = {dt0};
  for (const TimedPose& p : poses) t_after_list.push_back(dt0 + p.t);
  std::vector<std::vector<collision::Box2>> obj_now =
      PredictObjectBoxes(objects, t_after_list, ring, params);
  std::vector<std::vector<collision::Box2>> obj(objects.objects.size());
  for (size_t i = 0; i < objects.objects.size(); ++i) {
    obj[i].assign(obj_now[i].begin() + 1, obj_now[i].end());
  }
  const std::optional<collision::CollisionHit> hit = collision::FirstCollision(ego, obj);
  if (!hit) return std::nullopt;
  PlanCollision out;
  out.step = hit->step;
  out.object_index = static_cast<size_t>(hit->object);
  out.t = poses[static_cast<size_t>(hit->step)].t;
  if (!params.collision_ignore_unavoidable) return out;

  // The standing ego (its box now, at every step) against the same objects, one step before
  // the plan's first: now.
  const double cx = origin.x + params.ego_rear_axle_to_center_m * c;
  const double cy = origin.y + params.ego_rear_axle_to_center_m * s;
  const std::vector<collision::Box2> stand(poses.size() + 1,
                                           collision::Box2{cx, cy, origin.yaw, length, width});
  const auto plan_hits = collision::CollisionMatrix(ego, obj);         // [step][object]
  const auto stand_hits = collision::CollisionMatrix(stand, obj_now);  // [1 + step][object]
  for (size_t k = 0; k < poses.size(); ++k) {
    for (size_t i = 0; i < objects.objects.size(); ++i) {
      if (!plan_hits[k][i]) continue;
      // The first contact of object i with the plan is at step k (earlier steps had none).
      bool earlier_elsewhere = false;
      for (size_t j = 0; j < k && !earlier_elsewhere; ++j) earlier_elsewhere = plan_hits[j][i];
      if (earlier_elsewhere) continue;
      size_t first_stand = stand.size();
      for (size_t j = 0; j < stand.size(); ++j) {
        if (stand_hits[j][i]) {
          first_stand = j;
          break;
        }
      }
      // unavoidable: free now (j = 0), into the standing ego by the plan's contact
      // (j - 1 <= k), from behind: its centre behind the rear axle at the last sample before the
      // contact (a rear-end collision). Judged before the contact, not at it: a follower at
      // 8 m/s moves 4 m between two 0.5 s samples, so at the first sample in contact its box is
      // already deep in the ego's and its centre ahead of the rear axle.
      bool unavoidable = first_stand >= 1 && first_stand < stand.size() && first_stand - 1 <= k;
      if (unavoidable) {
        const collision::Box2& b = obj_now[i][first_stand - 1];
        unavoidable = c * (b.x - origin.x) + s * (b.y - origin.y) < 0.0;
      }
      if (unavoidable) continue;
      out.step = static_cast<int>(k);
      out.object_index = i;
      out.t = poses[k].t;
      return out;
    }
  }
  return std::nullopt;
}

}  // namespace runtime
}  // namespace sng
