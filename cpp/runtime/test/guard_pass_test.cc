// The guard's pass rule (guard.h, docs/guard.md "Passing a standing object"): the pieces, and
// Plan() over several cycles on the synthetic scene (route east along y = 0, ego at the origin).
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "runtime/collision_check.h"
#include "runtime/guard.h"
#include "runtime/planner.h"
#include "runtime/synthetic_scene.h"
#include "runtime/test/scene_inputs.h"
#include "runtime/test/straight_model.h"

namespace sng {
namespace runtime {
namespace {

object_t Car(int64_t id, double x, double y, double vx) {
  object_t o;
  o.id = id;
  o.object_class = object_t::CLASS_VEHICLE;
  o.x = x;
  o.y = y;
  o.yaw = 0.0;
  o.length = 4.5;
  o.width = 1.9;
  o.height = 1.5;
  o.vx = vx;
  o.vy = 0.0;
  return o;
}

// A same-direction lane 3.2 m left of the route over [0, 180) (the synthetic route's straight:
// it turns at s = 200), for route 1.
RouteLanes LeftLane(int64_t route_id = 1) {
  RouteLanes lanes;
  lanes.route_id = route_id;
  lanes.pieces = {{0.0, 120.0, 3.2, 0.0}, {120.0, 180.0, 3.2, -3.2}};
  return lanes;
}

struct World {
  std::vector<object_t> objects;
  std::optional<RouteLanes> lanes = LeftLane();
  std::optional<TrafficLightList> lights;
  // [-] the planner's clock over the world's (object_list_t.utime): 1/8 = a simulation running
  // 8x faster than real time
  double planner_clock_scale = 1.0;
};

// One cycle at `t_s` [s] with the ego at (x, y) heading east at vx, its state carried.
PlannerOutput Cycle(const World& w, double t_s, double x, double y, double vx,
                    const PlannerState& state, const PlannerParams& params = PlannerParams()) {
  const int64_t now =
      1'000'000 + static_cast<int64_t>(std::llround(t_s * w.planner_clock_scale * 1e6));
  SyntheticScene sc = MakeSyntheticScene(now, 64, 32, 0);
  sc.ego_state.x = x;
  sc.ego_state.y = y;
  sc.ego_state.vx = vx;
  sc.objects.utime = 1'000'000 + static_cast<int64_t>(std::llround(t_s * 1e6));  // world time
  sc.objects.objects = w.objects;
  sc.objects.num_objects = static_cast<int32_t>(w.objects.size());
  PlannerInputs in = InputsFromScene(sc, now);
  if (w.lanes) {
    in.route_lanes.value = *w.lanes;
    in.route_lanes.receive_utime = now;
  }
  if (w.lights) {
    in.traffic_lights.value = *w.lights;
    in.traffic_lights.receive_utime = now;
  }
  StraightModel model;
  PlannerOutput out = Plan(in, params, state, &model);
  for (const TimedPose& p : out.poses) {
    EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw));
  }
  if (!out.poses.empty()) {
    EXPECT_FALSE(CheckPlanCollision(out.poses, *in.ego_state.value, *in.objects.value, params))
        << out.reason;
  }
  return out;
}

// Cycles every 0.5 s from t0 to t1 [s] with the ego held at (x, 0) at vx; the last one's output.
PlannerOutput CyclesTo(const World& w, double t0, double t1, double x, double vx,
                       PlannerState state) {
  PlannerOutput out;
  for (double t = t0; t <= t1 + 1e-9; t += 0.5) {
    out = Cycle(w, t, x, 0, vx, state);
    state = out.next_state;
  }
  return out;
}

bool Passing(const PlannerOutput& out) {
  return out.driver == Driver::kGuard && out.reason.find("passing object") != std::string::npos;
}

TEST(GuardPassTest, LeftLaneAlongNeedsALaneOverTheWholeSpan) {
  RouteLanes lanes;
  lanes.pieces = {{0, 50, 3.2, 0}, {50, 80, 3.0, 0}, {90, 120, 3.2, 0}, {120, 150, 0, -3.2}};
  EXPECT_DOUBLE_EQ(LeftLaneAlong(lanes, 10, 40), 3.2);
  EXPECT_DOUBLE_EQ(LeftLaneAlong(lanes, 10, 70), 3.0);    // the smallest offset
  EXPECT_DOUBLE_EQ(LeftLaneAlong(lanes, 60, 100), 0.0);   // a gap at [80, 90)
  EXPECT_DOUBLE_EQ(LeftLaneAlong(lanes, 100, 130), 0.0);  // no left lane from 120
  EXPECT_DOUBLE_EQ(LeftLaneAlong(lanes, 140, 200), 0.0);  // past the last piece
  EXPECT_DOUBLE_EQ(LeftLaneAlong(RouteLanes{}, 0, 1), 0.0);
}

TEST(GuardPassTest, ProfileRampsBeforeAndAfterTheObject) {
  PlannerParams p;
  ObjectAhead ahead;
  ahead.id = 5;
  ahead.s_rear = 100;
  ahead.s_front = 104.5;
  const double front_m = p.ego_rear_axle_to_center_m + 0.5 * p.ego_length_m;
  const double rear_m = 0.5 * p.ego_length_m - p.ego_rear_axle_to_center_m;
  const PassProfile far = MakePassProfile(ahead, 40.0, 3.2, 1, p);
  EXPECT_NEAR(far.a1, 100 - 2 - front_m, 1e-9);  // the nose 2 m before the rear, beside it
  EXPECT_NEAR(far.a0, far.a1 - 20, 1e-9);
  EXPECT_NEAR(far.b0, 104.5 + 2 + rear_m, 1e-9);  // the tail 2 m past its front
  EXPECT_NEAR(far.b1, far.b0 + 20, 1e-9);
  EXPECT_DOUBLE_EQ(far.At(far.a0 - 1), 0.0);
  EXPECT_DOUBLE_EQ(far.At(0.5 * (far.a0 + far.a1)), 1.6);
  EXPECT_DOUBLE_EQ(far.At(far.a1), 3.2);
  EXPECT_DOUBLE_EQ(far.At(0.5 * (far.a1 + far.b0)), 3.2);
  EXPECT_DOUBLE_EQ(far.At(0.5 * (far.b0 + far.b1)), 1.6);
  EXPECT_DOUBLE_EQ(far.At(far.b1 + 1), 0.0);
  // the ego already inside the lane change's length: it starts where the ego is
  const PassProfile near = MakePassProfile(ahead, 85.0, 3.2, 1, p);
  EXPECT_DOUBLE_EQ(near.a0, 85.0);
  EXPECT_DOUBLE_EQ(near.At(85.0), 0.0);
}

TEST(GuardPassTest, PassesACarStandingInTheLaneIntoTheLeftLane) {
  World w;
  w.objects = {Car(100, 30, 0, 0)};
  // first seen standing: the guard waits for the pass, its nose guard_pass_standoff_m (15 m)
  // behind the car's rear (x = 27.75) at most
  const PlannerOutput first = Cycle(w, 0.0, 0, 0, 5.0, PlannerState());
  EXPECT_EQ(first.driver, Driver::kGuard) << first.reason;
  EXPECT_NE(first.reason.find("waiting to pass object 100 standing 0.0 s"), std::string::npos)
      << first.reason;
  const PlannerParams p;
  ASSERT_EQ(first.poses.size(), 8u);
  EXPECT_LE(first.poses.back().x + p.ego_rear_axle_to_center_m + 0.5 * p.ego_length_m,
            27.75 - 15.0 + 1e-6);
  ASSERT_TRUE(first.next_state.standing.has_value());
  EXPECT_EQ(first.next_state.standing->id, 100);
  // it has stood guard_pass_wait_s (2 s): the guard passes, into the lane 3.2 m left
  const PlannerOutput pass = CyclesTo(w, 0.5, 2.0, 0, 5.0, first.next_state);
  ASSERT_TRUE(Passing(pass)) << pass.reason;
  EXPECT_NE(pass.reason.find("in the lane on the left (3.20 m)"), std::string::npos);
  ASSERT_EQ(pass.poses.size(), 8u);
  EXPECT_LT(std::fabs(pass.poses[0].y), 0.3);
  EXPECT_GT(pass.poses.back().y, 2.0);
  EXPECT_GT(pass.poses.back().x, 15.0);
  ASSERT_TRUE(pass.next_state.pass.has_value());
  // beside it, the pass goes on and comes back to the route's lane
  const PlannerOutput beside = Cycle(w, 7.0, 30, 3.2, 6.0, pass.next_state);
  ASSERT_TRUE(Passing(beside)) << beside.reason;
  EXPECT_LT(beside.poses.back().y, -2.5);  // ego frame: the centerline is 3.2 m to the right
  // past the pass's end the model drives again
  const PlannerOutput after =
      Cycle(w, 12.0, 30 + (pass.next_state.pass->b1 - 80.0) + 1.0, 0, 6.0, beside.next_state);
  EXPECT_EQ(after.driver, Driver::kModel) << after.reason;
  EXPECT_FALSE(after.next_state.pass.has_value());
}

TEST(GuardPassTest, NoPassWithoutAFreeNamedLaneOrWhenTheCarMoves) {
  struct Case {
    std::string name;
    World world;
    PlannerParams params;
  };
  World base;
  base.objects = {Car(100, 30, 0, 0)};
  std::vector<Case> cases;
  cases.push_back({"no route_lanes_t", base, {}});
  cases.back().world.lanes.reset();
  cases.push_back({"route_lanes_t of another route", base, {}});
  cases.back().world.lanes = LeftLane(2);
  cases.push_back({"no lane on the left past the car", base, {}});
  cases.back().world.lanes->pieces = {{0.0, 90.0, 3.2, 0.0}, {90.0, 180.0, 0.0, -3.2}};
  cases.push_back({"a car in the left lane 20 m behind at 10 m/s (waits)", base, {}});
  cases.back().world.objects.push_back(Car(200, -20, 3.2, 10.0));
  cases.push_back({"a car standing in the left lane beside it (waits)", base, {}});
  cases.back().world.objects.push_back(Car(201, 31, 3.2, 0.0));
  cases.push_back({"the car ahead moves at 2 m/s", base, {}});
  cases.back().world.objects[0].vx = 2.0;
  cases.push_back({"the tail of a queue: another car stands 8 m ahead of it", base, {}});
  cases.back().world.objects.push_back(Car(202, 38, 0, 0.0));
  cases.push_back({"guard_pass off", base, {}});
  cases.back().params.guard_pass = false;
  cases.push_back({"a red light 15 m past the car", base, {}});
  TrafficLightList red;
  red.lights = {TrafficLight{9, LightState::kRed, 47.0, 0.0, 0.0, 3.2}};
  cases.back().world.lights = red;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    PlannerState state;
    for (double t : {0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0}) {
      const PlannerOutput out = Cycle(c.world, t, 0, 0, 5.0, state, c.params);
      EXPECT_FALSE(Passing(out)) << out.reason;
      EXPECT_FALSE(out.next_state.pass.has_value());
      state = out.next_state;
    }
  }
}

TEST(GuardPassTest, NoWaitingWhenAlreadyCloserThanTheStandoff) {
  World w;
  w.objects = {Car(100, 20, 0, 0)};  // the nose 13.9 m behind its rear
  const PlannerOutput out = Cycle(w, 0.0, 0, 0, 0.0, PlannerState());
  EXPECT_EQ(out.reason.find("waiting to pass"), std::string::npos) << out.reason;
}

TEST(GuardPassTest, TheCarMustStandForTheWholeWait) {
  World w;
  w.objects = {Car(100, 30, 0, 0)};
  World moving = w;
  moving.objects[0].vx = 3.0;
  World missed = w;
  missed.objects.clear();
  PlannerState state = Cycle(w, 0.0, 0, 0, 5.0, PlannerState()).next_state;
  // missed once, then seen moving once, then standing again within guard_pass_hold_s (1 s) of
  // the last sighting: it keeps its wait
  state = Cycle(missed, 0.4, 0, 0, 5.0, state).next_state;
  ASSERT_TRUE(state.standing.has_value());
  state = Cycle(moving, 0.8, 0, 0, 5.0, state).next_state;
  ASSERT_TRUE(state.standing.has_value());
  EXPECT_TRUE(Passing(CyclesTo(w, 1.0, 2.0, 0, 5.0, state)));
  // seen moving for longer than the hold: the wait starts again
  state = Cycle(w, 0.0, 0, 0, 5.0, PlannerState()).next_state;
  for (double t : {0.5, 1.0, 1.5}) state = Cycle(moving, t, 0, 0, 5.0, state).next_state;
  EXPECT_FALSE(state.standing.has_value());
  state = Cycle(w, 2.0, 0, 0, 5.0, state).next_state;
  EXPECT_FALSE(Passing(CyclesTo(w, 2.5, 3.5, 0, 5.0, state)));  // 1.5 s of standing
  EXPECT_TRUE(Passing(CyclesTo(w, 2.5, 4.0, 0, 5.0, state)));   // 2.0 s
}

TEST(GuardPassTest, StandingIsTimedOnTheObjectListsClock) {
  // the world runs 8x faster than the planner's clock (a closed-loop evaluation): the car has
  // stood 2 s of world time after 2 s of object-list stamps, 0.25 s of planner time
  World w;
  w.objects = {Car(100, 30, 0, 0)};
  w.planner_clock_scale = 1.0 / 8.0;
  EXPECT_FALSE(Passing(CyclesTo(w, 0.0, 1.5, 0, 5.0, PlannerState())));
  EXPECT_TRUE(Passing(CyclesTo(w, 0.0, 2.0, 0, 5.0, PlannerState())));
}

}  // namespace
}  // namespace runtime
}  // namespace sng
