// The plan check: contacts the ego causes reject a plan, contacts it cannot avoid do not.
#include "runtime/collision_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "runtime/planner.h"

namespace sng {
namespace runtime {
namespace {

// Straight ahead at `speed` [m/s], 8 poses at 0.5 s.
std::vector<TimedPose> Straight(double speed) {
  std::vector<TimedPose> out;
  for (double t : PlanTimes(8)) out.push_back({speed * t, 0.0, 0.0, t});
  return out;
}

ObjectList One(double x, double y, double vx, double yaw = 0.0, double vy = 0.0) {
  ObjectState o;
  o.id = 5;
  o.object_class = 1;
  o.x = x;
  o.y = y;
  o.yaw = yaw;
  o.length = 4.5;
  o.width = 1.9;
  o.height = 1.5;
  o.vx = vx;
  o.vy = vy;
  return ObjectList{0, {o}};
}

TEST(CollisionCheckTest, UnavoidableContactsDoNotRejectAPlan) {
  struct Case {
    std::string name;
    ObjectList objects;
    double ego_speed;
    bool counted;  // with collision_ignore_unavoidable (without it every case is a collision)
  };
  const std::vector<Case> cases = {
      {"a faster car from behind runs into the ego", One(-10, 0, 15), 5, false},
      {"a car from behind, the plan standing: the same contact", One(-10, 0, 8), 0, false},
      // A fast follower, sampled at 0.5 s: at the first sample in contact its centre is already
      // ahead of the rear axle (8 m/s: -3.5 m at 1.5 s, free, then +0.5 m at 2 s; 12 m/s: -5 m,
      // then +1 m); judged at the sample before, it comes from behind.
      {"a follower at 8 m/s, its centre past the rear axle at the first contact", One(-15.5, 0, 8),
       0, false},
      {"a follower at 12 m/s, its centre past the rear axle at the first contact", One(-23, 0, 12),
       0, false},
      {"a stopped car ahead: the plan drives into it", One(20, 0, 0), 10, true},
      {"an oncoming car: the plan meets it earlier than standing would", One(40, 0, -10), 10, true},
      {"a car crossing ahead into the standing ego: not from behind", One(4, -8, 0, M_PI / 2, 8), 0,
       true},
      {"a car overlapping the ego now: every plan touches it", One(3, 0, 0), 0, true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    PlannerParams p;
    EgoState ego;
    const std::vector<TimedPose> plan = Straight(c.ego_speed);
    EXPECT_EQ(CheckPlanCollision(plan, ego, c.objects, p).has_value(), c.counted);
    p.collision_ignore_unavoidable = false;
    EXPECT_TRUE(CheckPlanCollision(plan, ego, c.objects, p).has_value());
  }
}

TEST(CollisionCheckTest, EarliestCountedContactWins) {
  PlannerParams p;
  ObjectList objs = One(-10, 0, 15);  // unavoidable, first in the list
  objs.objects.push_back(One(25, 0, 0).objects[0]);
  objs.objects[1].id = 9;
  const std::optional<PlanCollision> hit = CheckPlanCollision(Straight(10), EgoState{}, objs, p);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->object_index, 1u);
  EXPECT_FALSE(CheckPlanCollision({}, EgoState{}, objs, p).has_value());
  EXPECT_FALSE(CheckPlanCollision(Straight(10), EgoState{}, ObjectList{}, p).has_value());
}

}  // namespace
}  // namespace runtime
}  // namespace sng
