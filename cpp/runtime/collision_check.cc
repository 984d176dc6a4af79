#include "runtime/collision_check.h"

#include <algorithm>
#include <cmath>

#include "collision/collision.h"

namespace sng {
namespace runtime {

std::optional<PlanCollision> CheckPlanCollision(const std::vector<TimedPose>& poses,
                                                const EgoState& origin,
                                                const ObjectList& objects,
                                                const PlannerParams& params) {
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
  std::vector<std::vector<collision::Box2>> obj(objects.objects.size());
  for (size_t i = 0; i < objects.objects.size(); ++i) {
    const ObjectState& o = objects.objects[i];
    obj[i].reserve(poses.size());
    for (const TimedPose& p : poses) {
      const double t = dt0 + p.t;
      obj[i].push_back(collision::Box2{o.x + o.vx * t, o.y + o.vy * t, o.yaw, o.length, o.width});
    }
  }
  const std::optional<collision::CollisionHit> hit = collision::FirstCollision(ego, obj);
  if (!hit) return std::nullopt;
  PlanCollision out;
  out.step = hit->step;
  out.object_index = static_cast<size_t>(hit->object);
  out.t = poses[static_cast<size_t>(hit->step)].t;
  return out;
}

}  // namespace runtime
}  // namespace sng
