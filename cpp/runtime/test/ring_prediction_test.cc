// Cars on a roundabout's ring predicted along it: the circle fit, the ring ahead on a route, the
// prediction, the plan check with it, and the ring-entry rule of the guard.
#include "runtime/ring_prediction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "runtime/collision_check.h"
#include "runtime/planner.h"
#include "runtime/test/scene_inputs.h"
#include "runtime/test/straight_model.h"

namespace sng {
namespace runtime {
namespace {

constexpr double kR = 15.0;  // [m] ring radius, centre (0, 0), driven counter-clockwise

// Approach from the south along x = 0 to the ring at (0, -15), half the ring counter-clockwise
// through (15, 0) to (0, 15), then north: entry maneuver at s = 45, exit at the end of the arc.
std::shared_ptr<const Route> RingRoute() {
  std::vector<Eigen::Vector2d> pts = {{0, -60}};
  for (int deg = -90; deg <= 90; deg += 5) {
    pts.emplace_back(kR * std::cos(deg * M_PI / 180.0), kR * std::sin(deg * M_PI / 180.0));
  }
  pts.emplace_back(0, 60);
  const Route bare(pts, {});
  const double exit_s = bare.cumulative_s()[pts.size() - 2];
  return std::make_shared<const Route>(
      pts, std::vector<Maneuver>{{45.0, Action::kEnterRoundabout, Hint::kNone, 2},
                                 {exit_s, Action::kNone, Hint::kTakeRoundaboutExit, 2}});
}

ObjectState Car(double x, double y, double vx, double vy) {
  ObjectState o;
  o.id = 4;
  o.object_class = 1;
  o.x = x;
  o.y = y;
  o.yaw = std::atan2(vy, vx);
  o.length = 4.6;
  o.width = 1.85;
  o.height = 1.5;
  o.vx = vx;
  o.vy = vy;
  return o;
}

// A car on the ring at angle `deg`, counter-clockwise at `speed`.
ObjectState RingCar(double deg, double speed) {
  const double a = deg * M_PI / 180.0;
  return Car(kR * std::cos(a), kR * std::sin(a), -speed * std::sin(a), speed * std::cos(a));
}

TEST(RingPredictionTest, FitCircle) {
  std::vector<Eigen::Vector2d> arc;
  for (int deg = 10; deg <= 100; deg += 10) {
    arc.emplace_back(1e5 + 20 * std::cos(deg * M_PI / 180), -5e4 + 20 * std::sin(deg * M_PI / 180));
  }
  double residual = -1;
  const std::optional<Ring> c = FitCircle(arc, &residual);
  ASSERT_TRUE(c.has_value());
  EXPECT_NEAR(c->cx, 1e5, 1e-6);
  EXPECT_NEAR(c->cy, -5e4, 1e-6);
  EXPECT_NEAR(c->radius, 20.0, 1e-6);
  EXPECT_LT(residual, 1e-6);
  EXPECT_FALSE(FitCircle({{0, 0}, {1, 1}, {2, 2}, {3, 3}}).has_value());  // collinear
  EXPECT_FALSE(FitCircle({{0, 0}, {1, 1}}).has_value());
}

TEST(RingPredictionTest, TheRingAheadIsTheRoutesArcFromEntryToExit) {
  const std::shared_ptr<const Route> route = RingRoute();
  const PlannerParams p;
  const std::optional<Ring> ring = RingAhead(*route, 0.0, 80.0, p);
  ASSERT_TRUE(ring.has_value());
  EXPECT_NEAR(ring->cx, 0.0, 0.05);
  EXPECT_NEAR(ring->cy, 0.0, 0.05);
  EXPECT_NEAR(ring->radius, kR, 0.05);
  EXPECT_DOUBLE_EQ(ring->entry_s, 45.0);
  EXPECT_TRUE(RingAhead(*route, 60.0, 80.0, p).has_value());                 // on the ring
  EXPECT_FALSE(RingAhead(*route, 0.0, 30.0, p).has_value());                 // entry beyond reach
  EXPECT_FALSE(RingAhead(*route, ring->exit_s + 1.0, 80.0, p).has_value());  // passed
  // a "roundabout" on a straight road fits no circle; a route without one has none
  const Route straight({{0, 0}, {50, 0}, {100, 0}},
                       {{20, Action::kEnterRoundabout, Hint::kNone, 1},
                        {40, Action::kNone, Hint::kTakeRoundaboutExit, 1}});
  EXPECT_FALSE(RingAhead(straight, 0.0, 80.0, p).has_value());
  EXPECT_FALSE(RingAhead(Route({{0, 0}, {100, 0}}, {}), 0.0, 80.0, p).has_value());
  PlannerParams narrow;
  narrow.ring_max_radius_m = 10.0;  // the 15 m ring is a bend then
  EXPECT_FALSE(RingAhead(*route, 0.0, 80.0, narrow).has_value());
  // the entry maneuver 5 m before the ring (the junction's lane onto it, here straight): the
  // ends left out of the fit find the ring; fitted whole, the straight piece fails the fit
  const Route early(route->points(),
                    {{40.0, Action::kEnterRoundabout, Hint::kNone, 2}, route->maneuvers()[1]});
  const std::optional<Ring> trimmed = RingAhead(early, 0.0, 80.0, p);
  ASSERT_TRUE(trimmed.has_value());
  EXPECT_NEAR(trimmed->radius, kR, 0.05);
  EXPECT_DOUBLE_EQ(trimmed->entry_s, 40.0);
  PlannerParams whole;
  whole.ring_end_trim_m = 0.0;
  EXPECT_FALSE(RingAhead(early, 0.0, 80.0, whole).has_value());
}

TEST(RingPredictionTest, ACirculatingCarIsPredictedAlongTheRing) {
  const PlannerParams p;
  const std::optional<Ring> ring = RingAhead(*RingRoute(), 0.0, 80.0, p);
  ASSERT_TRUE(ring.has_value());
  const double quarter_s = 0.5 * M_PI * kR / 8.0;  // a quarter of the ring at 8 m/s
  ObjectList objs{0, {RingCar(0, 8), Car(kR, 0, 8, 0), RingCar(0, 0.5)}};
  EXPECT_TRUE(Circulates(objs.objects[0], *ring, p));
  EXPECT_FALSE(Circulates(objs.objects[1], *ring, p));  // leaving radially
  EXPECT_FALSE(Circulates(objs.objects[2], *ring, p));  // too slow: standing
  const auto boxes = PredictObjectBoxes(objs, {0.0, quarter_s}, &*ring, p);
  EXPECT_NEAR(boxes[0][1].x, 0.0, 0.1);  // at (0, 15), heading -x
  EXPECT_NEAR(boxes[0][1].y, kR, 0.1);
  EXPECT_NEAR(std::cos(boxes[0][1].yaw), -1.0, 1e-3);
  EXPECT_NEAR(boxes[1][1].x, kR + 8 * quarter_s, 1e-9);  // constant velocity
  EXPECT_NEAR(boxes[1][1].y, 0.0, 1e-9);
  const auto cv = PredictObjectBoxes(objs, {0.0, quarter_s}, nullptr, p);
  EXPECT_NEAR(cv[0][1].y, 8 * quarter_s, 1e-9);  // without the ring: its tangent
}

TEST(RingPredictionTest, TheCheckSeesTheRingNotTheTangent) {
  const PlannerParams p;
  const std::optional<Ring> ring = RingAhead(*RingRoute(), 0.0, 80.0, p);
  ASSERT_TRUE(ring.has_value());
  EgoState ego;  // rear axle 7 m before the ring, heading north: the nose 3 m before it
  ego.x = 0;
  ego.y = -22;
  ego.yaw = M_PI / 2;
  std::vector<TimedPose> stand, go;
  for (double t : PlanTimes(8)) {
    stand.push_back({0, 0, 0, t});
    go.push_back({4.0 * t, 0, 0, t});
  }
  // a car 45 degrees before the entry: its tangent runs through the waiting ego, the ring
  // takes it past the entry in front of it
  const ObjectList objs{0, {RingCar(-135, 8)}};
  EXPECT_TRUE(CheckPlanCollision(stand, ego, objs, p).has_value());
  EXPECT_FALSE(CheckPlanCollision(stand, ego, objs, p, &*ring).has_value());
  // driving in at 4 m/s meets it at the entry
  const std::optional<PlanCollision> hit = CheckPlanCollision(go, ego, objs, p, &*ring);
  ASSERT_TRUE(hit.has_value());
  EXPECT_LE(hit->t, 2.0);
}

// The planner on the ring route, the ego standing with its nose 3 m before the entry, a model
// that plans to stand (its speed is the ego's, 0).
class RingEntryRuleTest : public ::testing::Test {
 protected:
  static constexpr int64_t kT0 = 10'000'000;  // [us]
  PlannerInputs At(int64_t now, const std::vector<ObjectState>& objects = {}) const {
    const SyntheticScene sc = MakeSyntheticScene(now);
    PlannerInputs in = InputsFromScene(sc, now);
    in.route.value->route = RingRoute();
    in.route.value->destination_s = in.route.value->route->length();
    EgoState& e = *in.ego_state.value;
    e.x = 0;
    e.y = -22;
    e.yaw = M_PI / 2;
    e.vx = e.vy = e.ax = e.ay = e.yaw_rate = 0;
    e.utime = now;
    in.objects.value = ObjectList{now, objects};
    return in;
  }
  StraightModel model;
  PlannerParams params;
};

TEST_F(RingEntryRuleTest, AModelStandingAtTheEntryHandsOverToTheGuardForAGap) {
  PlannerOutput out = Plan(At(kT0), params, PlannerState(), &model);
  ASSERT_EQ(out.driver, Driver::kModel) << out.reason;  // standing is the model's to decide
  ASSERT_TRUE(out.next_state.ring_wait.has_value());
  EXPECT_EQ(out.next_state.ring_wait->since_utime, kT0);
  out = Plan(At(kT0 + 3'000'000), params, out.next_state, &model);
  EXPECT_EQ(out.driver, Driver::kModel) << out.reason;  // 3 s < guard_ring_unstick_s
  // a car on the ring about to pass the entry: the guard's plan would meet it, so it brakes
  const PlannerState waited = out.next_state;
  PlannerOutput busy = Plan(At(kT0 + 6'000'000, {RingCar(-165, 8)}), params, waited, &model);
  EXPECT_EQ(busy.driver, Driver::kBrake) << busy.reason;
  EXPECT_NE(busy.reason.find("model plan stands 6.0 s at the roundabout entry"), std::string::npos)
      << busy.reason;
  // the ring free: the guard enters, and keeps driving until the nose is past the entry
  out = Plan(At(kT0 + 6'000'000), params, busy.next_state, &model);
  ASSERT_EQ(out.driver, Driver::kGuard) << out.reason;
  EXPECT_GT(out.poses.back().x, 3.0);  // it moves
  EXPECT_FALSE(CheckPlanCollision(out.poses, *At(kT0).ego_state.value, ObjectList{}, params));
  ASSERT_TRUE(out.next_state.ring_wait && out.next_state.ring_wait->handed_over);
  PlannerInputs rolling = At(kT0 + 6'500'000);
  rolling.ego_state.value->vx = 1.0;
  out = Plan(rolling, params, out.next_state, &model);
  EXPECT_EQ(out.driver, Driver::kGuard) << out.reason;
  EXPECT_NE(out.reason.find("entering the roundabout"), std::string::npos) << out.reason;
  // off: the model stands as long as it likes
  params.guard_ring_unstick_s = 0;
  EXPECT_EQ(Plan(At(kT0 + 6'000'000), params, waited, &model).driver, Driver::kModel);
}

TEST_F(RingEntryRuleTest, TheWaitingEgoIsNotHitByTheTangentOfAPassingCar) {
  // the car 45 degrees before the entry (TheCheckSeesTheRingNotTheTangent): with the ring the
  // model's standing plan drives; predicted on its tangent it "collides" and the ego brakes
  const PlannerInputs in = At(kT0, {RingCar(-135, 8)});
  EXPECT_EQ(Plan(in, params, PlannerState(), &model).driver, Driver::kModel);
  params.ring_prediction = false;
  const PlannerOutput cv = Plan(in, params, PlannerState(), &model);
  EXPECT_EQ(cv.driver, Driver::kBrake) << cv.reason;
  EXPECT_NE(cv.reason.find("model plan collides with object 4"), std::string::npos) << cv.reason;
}

TEST_F(RingEntryRuleTest, AMovingModelOrOneFarFromTheEntryIsLeftAlone) {
  PlannerState state;
  state.ring_wait = RingWait{0, 45.0, kT0 - 10'000'000, false};
  PlannerInputs in = At(kT0);
  state.ring_wait->route_id = in.route.value->route_id;
  in.ego_state.value->y = -40;  // the nose 21 m before the entry
  PlannerOutput out = Plan(in, params, state, &model);
  EXPECT_EQ(out.driver, Driver::kModel) << out.reason;
  EXPECT_FALSE(out.next_state.ring_wait.has_value());
  in = At(kT0);
  in.ego_state.value->vx = 2.0;  // rolling towards the entry: the model's plan moves
  out = Plan(in, params, state, &model);
  EXPECT_EQ(out.driver, Driver::kModel) << out.reason;
}

}  // namespace
}  // namespace runtime
}  // namespace sng
