// The guard (guard.h) alone and inside Plan(): scenarios as data with explicit checks.
#include "runtime/guard.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "runtime/collision_check.h"
#include "runtime/converters.h"
#include "runtime/planner.h"
#include "runtime/synthetic_scene.h"
#include "runtime/test/scene_inputs.h"
#include "runtime/test/straight_model.h"

namespace sng {
namespace runtime {
namespace {

const std::vector<double> kTimes = PlanTimes(8);

object_t Car(int64_t id, double x, double y, double vx, double vy = 0.0, double yaw = 0.0) {
  object_t o;
  o.id = id;
  o.object_class = object_t::CLASS_VEHICLE;
  o.x = x;
  o.y = y;
  o.yaw = yaw;
  o.length = 4.5;
  o.width = 1.9;
  o.height = 1.5;
  o.vx = vx;
  o.vy = vy;
  return o;
}

// The synthetic scene (route east along y = 0 from x = -50, a left turn at x = 150; ego at the
// origin, 10 m/s) with the given objects instead of the parked ones.
PlannerInputs Inputs(const std::vector<object_t>& objects, double ego_y = 0.0,
                     double ego_vx = 10.0) {
  SyntheticScene sc = MakeSyntheticScene(1000, 64, 32, 0);
  sc.ego_state.y = ego_y;
  sc.ego_state.vx = ego_vx;
  sc.objects.objects = objects;
  sc.objects.num_objects = static_cast<int32_t>(objects.size());
  return InputsFromScene(sc, 1000);
}

bool AllFinite(const std::vector<TimedPose>& poses) {
  for (const TimedPose& p : poses) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.yaw) ||
        !std::isfinite(p.t)) {
      return false;
    }
  }
  return true;
}

// Checks on one Plan() output.
using Check = std::function<void(const PlannerOutput&, const PlannerInputs&)>;

Check DrivenBy(Driver d) {
  return [d](const PlannerOutput& out, const PlannerInputs&) {
    EXPECT_EQ(out.driver, d) << DriverName(out.driver) << ": " << out.reason;
    EXPECT_TRUE(out.valid);
    const std::string prefix = d == Driver::kGuard   ? kGuardReasonPrefix
                               : d == Driver::kBrake ? kBrakeReasonPrefix
                                                     : "";
    EXPECT_EQ(out.reason.rfind(prefix, 0), 0u) << out.reason;
    EXPECT_EQ(out.status, d == Driver::kModel ? PlanStatus::kOk : PlanStatus::kFallbackBrake);
  };
}
Check ReasonHas(const std::string& text) {
  return [text](const PlannerOutput& out, const PlannerInputs&) {
    EXPECT_NE(out.reason.find(text), std::string::npos) << out.reason;
  };
}
Check NoCollision() {
  return [](const PlannerOutput& out, const PlannerInputs& in) {
    EXPECT_FALSE(
        CheckPlanCollision(out.poses, *in.ego_state.value, *in.objects.value, PlannerParams()))
        << out.reason;
  };
}
// [m] the last pose's x within [lo, hi].
Check FinalX(double lo, double hi) {
  return [lo, hi](const PlannerOutput& out, const PlannerInputs&) {
    ASSERT_EQ(out.poses.size(), 8u);
    EXPECT_GE(out.poses.back().x, lo) << out.reason;
    EXPECT_LE(out.poses.back().x, hi) << out.reason;
  };
}
// [m] every pose within this of the route centerline y = 0.
Check OnCenterline(double tol_m) {
  return [tol_m](const PlannerOutput& out, const PlannerInputs&) {
    for (const TimedPose& p : out.poses) EXPECT_LE(std::fabs(p.y), tol_m) << out.reason;
  };
}
Check LeadIs(int64_t id) {
  return [id](const PlannerOutput& out, const PlannerInputs&) {
    ASSERT_TRUE(out.guard_lead_object_id.has_value()) << out.reason;
    EXPECT_EQ(*out.guard_lead_object_id, id);
  };
}
Check Monotonic() {
  return [](const PlannerOutput& out, const PlannerInputs&) {
    for (size_t k = 1; k < out.poses.size(); ++k) {
      EXPECT_GE(out.poses[k].x, out.poses[k - 1].x - 1e-9) << "pose " << k;
    }
  };
}

// [m/s] the plan's speed over its last 0.5 s at least this.
Check MovingAtEnd(double min_mps) {
  return [min_mps](const PlannerOutput& out, const PlannerInputs&) {
    ASSERT_EQ(out.poses.size(), 8u);
    EXPECT_GE((out.poses[7].x - out.poses[6].x) / 0.5, min_mps) << out.reason;
  };
}

struct Scenario {
  std::string name;
  std::vector<object_t> objects;
  double drift_mps = 0;  // the model's sideways drift
  bool guard = true;
  double ego_y = 0;
  double ego_vx = 10;
  std::vector<Check> checks;
  double speed_scale = 1;          // the model's plan's speed over the ego's
  bool follow_model_speed = true;  // guard_follow_model_speed
};

TEST(GuardTest, Scenarios) {
  // a table, one scenario per entry with its fields packed as written:
  // clang-format off
  const std::vector<Scenario> scenarios = {
      {"clear road: the model's plan is kept", {Car(7, 20, 6.0, 0)}, 0, true, 0, 10,
       {DrivenBy(Driver::kModel), FinalX(40, 40), NoCollision()}},
      {"lead car stopped 30 m ahead: the guard stops behind it",
       {Car(100, 30, 0, 0)}, 0, true, 0, 10,
       {DrivenBy(Driver::kGuard), ReasonHas("model plan collides with object 100"),
        ReasonHas("behind object 100"), LeadIs(100), NoCollision(), Monotonic(),
        FinalX(12, 30 - 2.25 - 3.9), OnCenterline(1e-6)}},
      {"lead car moving at 5 m/s 25 m ahead: the guard follows it",
       {Car(100, 25, 0, 5)}, 0, true, 0, 10,
       {DrivenBy(Driver::kGuard), LeadIs(100), NoCollision(), Monotonic(),
        // more than braking to a stop (16.7 m), less than the lead's 45 m - its half length
        FinalX(20, 45 - 2.25 - 3.9)}},
      {"a car crossing 15 m ahead, out of the lane in 1.6 s: the guard waits, then moves on",
       {Car(100, 15, -3.0, 0, 4.0, M_PI / 2)}, 0, true, 0, 10,
       {DrivenBy(Driver::kGuard), NoCollision(), Monotonic(), MovingAtEnd(1.0)}},
      {"the model's plan drifts off the route: the guard keeps the lane at the model's speed",
       {}, 1.5, true, 0, 10,
       // (smoothed from the ego's velocity along x, the plan bends out: 6.08 m, a longer arc)
       {DrivenBy(Driver::kGuard), ReasonHas("leaves the route corridor: pose 7 is 6.08 m"),
        OnCenterline(1e-6), FinalX(39.9, 4 * std::hypot(10.0, 1.5) + 0.1)}},
      {"drift within the corridor: the model's plan is kept", {}, 0.2, true, 0, 10,
       {DrivenBy(Driver::kModel)}},
      {"guard off: the drifting plan is kept", {}, 1.5, false, 0, 10,
       {DrivenBy(Driver::kModel)}},
      {"guard off: braking along the model's path", {Car(100, 30, 0, 0)}, 0, false, 0, 10,
       {DrivenBy(Driver::kBrake), ReasonHas("comfortable braking at 3.0 m/s^2"),
        FinalX(100.0 / 6.0 - 1e-9, 100.0 / 6.0 + 1e-9)}},
      {"a stopped car 5.85 m ahead of the nose at 10 m/s: even the guard collides, braking",
       {Car(100, 12, 0, 0)}, 0, true, 0, 10,
       {DrivenBy(Driver::kBrake), ReasonHas("guard plan collides with object 100"),
        ReasonHas("emergency braking at 8.0 m/s^2"), OnCenterline(1e-6)}},
      {"the ego 1.5 m left of the centerline, lead stopped: the guard returns to the lane",
       {Car(100, 40, 0, 0)}, 0, true, 1.5, 10,
       {DrivenBy(Driver::kGuard), NoCollision(),
        [](const PlannerOutput& out, const PlannerInputs&) {
          ASSERT_EQ(out.poses.size(), 8u);
          EXPECT_GT(out.poses[0].y, -1.5 - 0.2);  // ego frame: the centerline is at y = -1.5
          EXPECT_NEAR(out.poses.back().y, -1.5, 0.05);
        }}},
      {"the model slows to half speed and drifts: the guard keeps its speed",
       {}, 1.5, true, 0, 10,
       {DrivenBy(Driver::kGuard), Monotonic(), FinalX(4 * std::hypot(5.0, 1.5) - 1e-9,
                                                      4 * std::hypot(5.0, 1.5) + 1e-9)},
       0.5},
      {"the same with guard_follow_model_speed off: the IDM's speed",
       {}, 1.5, true, 0, 10, {DrivenBy(Driver::kGuard), FinalX(40, 40 + 0.5 * 1.5 * 16)}, 0.5,
       false},
      {"the model brakes harder than the car can: the guard brakes at 8 m/s^2",
       {}, 1.5, true, 0, 10, {DrivenBy(Driver::kGuard), FinalX(100.0 / 16 - 1e-9, 7)}, 0.0},
      {"standing behind a stopped car: the guard stands", {Car(100, 9, 0, 0)}, 0, true, 0, 0,
       {[](const PlannerOutput& out, const PlannerInputs&) {
          EXPECT_TRUE(out.valid);
          for (const TimedPose& p : out.poses) EXPECT_NEAR(p.x, 0.0, 1e-9) << out.reason;
        }}},
  };
  // clang-format on
  for (const Scenario& sc : scenarios) {
    SCOPED_TRACE(sc.name);
    StraightModel model;
    model.drift_mps = sc.drift_mps;
    model.speed_scale = sc.speed_scale;
    PlannerParams params;
    params.guard_enabled = sc.guard;
    params.guard_follow_model_speed = sc.follow_model_speed;
    const PlannerInputs in = Inputs(sc.objects, sc.ego_y, sc.ego_vx);
    const PlannerOutput out = Plan(in, params, PlannerState(), &model);
    ASSERT_TRUE(AllFinite(out.poses));
    for (const Check& check : sc.checks) check(out, in);
  }
}

TEST(GuardTest, StopsBeforeTheDestination) {
  const PlannerInputs in = Inputs({});
  const RouteWindow w = MakeRouteWindow(*in.route.value->route, 50.0, 120.0);
  PlannerParams p;
  // destination 20 m ahead of the rear axle: the nose (rear axle -> centre + half the length
  // ahead of it, the vehicle of cpp/vehicle/vehicle.h) stops before 19 m
  const double front_m = p.ego_rear_axle_to_center_m + 0.5 * p.ego_length_m;
  const GuardPlan g = PlanGuard(w, 0.0, 70.0, *in.ego_state.value, ObjectList{}, p, kTimes);
  ASSERT_EQ(g.poses.size(), 8u);
  EXPECT_NEAR(g.stop_ahead_m, 20.0 - 1.0 - front_m, 1e-9);
  EXPECT_LE(g.poses.back().x + front_m, 19.0 + 1e-6);
  EXPECT_GT(g.poses.back().x, 5.0);
  EXPECT_FALSE(g.lead_object_id.has_value());
}

TEST(GuardTest, SlowsForTheCurveAhead) {
  const PlannerInputs in = Inputs({});
  PlannerParams p;
  // 150 m before the 10 m radius turn: the cap; 20 m before it: sqrt(2 * 10 + 2 * 1 * 20).
  const RouteWindow far = MakeRouteWindow(*in.route.value->route, 50.0, 120.0);
  EXPECT_DOUBLE_EQ(PlanGuard(far, 0, 1e9, *in.ego_state.value, {}, p, kTimes).desired_speed_mps,
                   p.guard_max_speed_mps);
  const RouteWindow near = MakeRouteWindow(*in.route.value->route, 180.0, 120.0);
  const double v0 = PlanGuard(near, 0, 1e9, *in.ego_state.value, {}, p, kTimes).desired_speed_mps;
  EXPECT_GT(v0, 4.0);
  EXPECT_LT(v0, 8.5);
}

TEST(GuardTest, CorridorCheck) {
  const PlannerInputs in = Inputs({});
  const RouteWindow w = MakeRouteWindow(*in.route.value->route, 50.0, 100.0);
  PlannerParams p;
  EgoState ego = *in.ego_state.value;
  EXPECT_EQ(CheckCorridor({}, ego, w, p).pose, -1);
  EXPECT_FALSE(CheckCorridor({}, ego, w, p).leaves);
  const CorridorCheck left = CheckCorridor({{5, 1, 0, 0.5}, {10, -4, 0, 1}}, ego, w, p);
  EXPECT_EQ(left.pose, 1);
  EXPECT_NEAR(left.max_offset_m, 4.0, 1e-9);
  EXPECT_TRUE(left.leaves);
  ego.y = 3.0;  // the ego itself off the centerline: offsets are from the route, not the ego
  EXPECT_NEAR(CheckCorridor({{5, 0, 0, 0.5}}, ego, w, p).max_offset_m, 3.0, 1e-9);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(CheckCorridor({{nan, 0, 0, 0.5}}, ego, w, p).leaves);
}

// The ego 2 m left of a straight centerline at 10 m/s: the guard's own path returns within
// max(8, 2 s x 10 m/s) = 20 m (smoothstep); a model plan no farther off than that (plus the
// corridor) on the ego's side is kept, one that stays out or crosses to the other side is not.
TEST(GuardTest, CorridorAllowsTheGuardsOwnWayBackFromTheEgosOffset) {
  const PlannerInputs in = Inputs({}, 2.0, 10.0);
  const EgoState& ego = *in.ego_state.value;
  const RouteWindow w = MakeRouteWindow(*in.route.value->route, 50.0, 100.0);
  const PlannerParams p;
  // 5 m ahead: the guard is 2 (1 - smoothstep(0.25)) = 1.69 m left, so 2.69 m are allowed
  const CorridorCheck back = CheckCorridor({{5, -0.2, 0, 0.5}}, ego, w, p, 10.0, 2.0);
  EXPECT_FALSE(back.leaves) << back.allowed_m;
  EXPECT_NEAR(back.allowed_m, p.guard_corridor_m + 2.0 * (1.0 - 0.25 * 0.25 * 2.5), 1e-6);
  EXPECT_TRUE(CheckCorridor({{5, -0.2, 0, 0.5}}, ego, w, p, 10.0, 0.0).leaves);  // not told
  EXPECT_TRUE(CheckCorridor({{5, -3.5, 0, 0.5}}, ego, w, p, 10.0, 2.0).leaves);  // across
  EXPECT_TRUE(CheckCorridor({{25, 0, 0, 0.5}}, ego, w, p, 10.0, 2.0).leaves);    // stays out
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(CheckCorridor({{25, 0, 0, 0.5}}, ego, w, p, 10.0, nan).leaves);  // NaN: 0
}

TEST(GuardTest, ChordSagitta) {
  EXPECT_EQ(ChordSagittaM(0.0, 10.0), 0.0);
  EXPECT_EQ(ChordSagittaM(0.1, 0.0), 0.0);
  EXPECT_EQ(ChordSagittaM(0.1, -1.0), 0.0);
  EXPECT_EQ(ChordSagittaM(std::nan(""), 10.0), 0.0);
  // R = 10 m, 10 m of arc (1 rad): R (1 - cos(0.5))
  EXPECT_NEAR(ChordSagittaM(0.1, 10.0), 10.0 * (1.0 - std::cos(0.5)), 1e-12);
  EXPECT_NEAR(ChordSagittaM(-0.1, 10.0), 10.0 * (1.0 - std::cos(0.5)), 1e-12);  // either turn
  EXPECT_NEAR(ChordSagittaM(1e-7, 10.0), 1e-7 * 100.0 / 8.0, 1e-15);            // kappa c^2 / 8
  EXPECT_NEAR(ChordSagittaM(M_PI / 10.0, 10.0), 10.0 / M_PI, 1e-12);            // a half circle: R
  EXPECT_NEAR(ChordSagittaM(1.0, 10.0), 2.0, 1e-12);  // > a full turn: 2 R
}

// World points (x, y) as ego-frame poses of `ego`, 0.5 s apart.
std::vector<TimedPose> EgoFrame(const EgoState& ego, const std::vector<std::array<double, 2>>& w) {
  std::vector<TimedPose> out;
  const double c = std::cos(ego.yaw), s = std::sin(ego.yaw);
  for (size_t k = 0; k < w.size(); ++k) {
    const double dx = w[k][0] - ego.x, dy = w[k][1] - ego.y;
    out.push_back({c * dx + s * dy, -s * dx + c * dy, 0.0, 0.5 * (k + 1.0)});
  }
  return out;
}

// Points every `step_m` along the polyline `v` (world), from its first vertex (excluded).
std::vector<std::array<double, 2>> Along(const std::vector<std::array<double, 2>>& v, double step_m,
                                         int count) {
  std::vector<std::array<double, 2>> out;
  double want = step_m, done = 0.0;
  for (size_t i = 1; i < v.size() && static_cast<int>(out.size()) < count; ++i) {
    const double len = std::hypot(v[i][0] - v[i - 1][0], v[i][1] - v[i - 1][1]);
    while (want <= done + len + 1e-12 && static_cast<int>(out.size()) < count) {
      const double f = (want - done) / len;
      out.push_back(
          {v[i - 1][0] + f * (v[i][0] - v[i - 1][0]), v[i - 1][1] + f * (v[i][1] - v[i - 1][1])});
      want += step_m;
    }
    done += len;
  }
  return out;
}

// The synthetic route's left turn: a quarter circle of 10 m radius about (150, 10) from
// (150, 0) to (160, 10). The ego at (140, 0) heading east.
TEST(GuardTest, CorridorOnACurveAllowsTheNavigationChordsInsideOnly) {
  const PlannerInputs in = Inputs({});
  EgoState ego = *in.ego_state.value;
  ego.x = 140.0;
  const RouteWindow w = MakeRouteWindow(*in.route.value->route, 190.0, 60.0);
  const PlannerParams p;
  // The model's chords from the ego (s = 190): [190, 200] straight, [200, 210] on the arc from
  // 0 to 1 rad; 45 degrees lies on the latter, R (cos(pi/4 - 1/2) - cos(1/2)) = 0.82 m inside
  // it (at most the sagitta, 1.22 m, at the chord's middle).
  const double chord = 10.0, cut45 = 10.0 * (std::cos(M_PI / 4 - 0.5) - std::cos(0.5));
  EXPECT_LT(cut45, ChordSagittaM(0.1, chord));
  // A point on the arc at 45 degrees, moved `d` towards the centre (inside, d > 0) or away.
  auto at45 = [&](double d) {
    const double r = 10.0 - d;
    return EgoFrame(ego, {{150 + r * std::sin(M_PI / 4), 10 - r * std::cos(M_PI / 4)}});
  };
  const CorridorCheck inside = CheckCorridor(at45(1.5), ego, w, p, chord);  // 1.82 allowed
  EXPECT_FALSE(inside.leaves);
  EXPECT_NEAR(inside.offset_m, 1.5, 0.02);
  EXPECT_NEAR(inside.allowed_m, p.guard_corridor_m + cut45, 0.01);
  EXPECT_TRUE(CheckCorridor(at45(1.5), ego, w, p).leaves);          // the fixed 1 m corridor
  EXPECT_TRUE(CheckCorridor(at45(-1.5), ego, w, p, chord).leaves);  // wide of the curve
  EXPECT_TRUE(CheckCorridor(at45(2.0), ego, w, p, chord).leaves);   // inside past the chord
  // On the straight before the turn (more than a chord from it) no allowance.
  const CorridorCheck straight = CheckCorridor(EgoFrame(ego, {{135, 1.2}}), ego, w, p, chord);
  EXPECT_TRUE(straight.leaves);
  EXPECT_NEAR(straight.allowed_m, p.guard_corridor_m, 1e-12);
}

// A plan along the 10 m chords of the turn (what the model is shown: the navigation path every
// path_spacing_m) cuts the arc by up to 1.22 m: on the lane, and the model keeps driving; the
// same plan pushed 1.5 m out of the turn, or drifting 3 m inside, is the guard's.
// A right-angle corner of the route (no arc, the limit of a tight turn) inside the model's
// chord [45, 55] (the ego at s = 45): the chord from (45, 0) to (50, 5) cuts it by 3.54 m at the
// corner, not by a radius; an ego at s = 40 has a path point on the corner: no cut.
TEST(GuardTest, CorridorAtACornerAllowsTheChordsCutOnly) {
  const Route corner(std::vector<Eigen::Vector2d>{{0, 0}, {50, 0}, {50, 50}}, {});
  const PlannerParams p;
  EgoState ego;
  ego.x = 45;
  const RouteWindow w = MakeRouteWindow(corner, 45.0, 40.0);
  // On the corner's bisector, `d` from the corner inside (d > 0) or outside: d / sqrt 2 from
  // both legs (d from the corner point outside).
  auto bisector = [&](const EgoState& e, double d) {
    return EgoFrame(e, {{50 - d / std::sqrt(2.0), d / std::sqrt(2.0)}});
  };
  const CorridorCheck in3 = CheckCorridor(bisector(ego, 3.0), ego, w, p, 10.0);
  EXPECT_NEAR(in3.offset_m, 3.0 / std::sqrt(2.0), 1e-6);
  EXPECT_FALSE(in3.leaves) << in3.allowed_m;
  EXPECT_TRUE(CheckCorridor(bisector(ego, 3.0), ego, w, p).leaves);  // the fixed corridor
  EXPECT_TRUE(CheckCorridor(bisector(ego, 7.0), ego, w, p, 10.0).leaves);
  EXPECT_TRUE(CheckCorridor(bisector(ego, -2.0), ego, w, p, 10.0).leaves);  // outside
  for (double d = -5.0; d <= 10.0; d += 0.5) {
    EXPECT_LE(CheckCorridor(bisector(ego, d), ego, w, p, 10.0).allowed_m,
              p.guard_corridor_m + 10.0 / (2.0 * std::sqrt(2.0)) + 1e-9)
        << d;
  }
  EgoState at40;
  at40.x = 40;
  const RouteWindow w40 = MakeRouteWindow(corner, 40.0, 40.0);
  EXPECT_TRUE(CheckCorridor(bisector(at40, 3.0), at40, w40, p, 10.0).leaves);
}

TEST(GuardTest, ChordCuttingPlanOnACurveKeepsTheModel) {
  PlannerInputs in = Inputs({});
  in.ego_state.value->x = 140.0;
  in.ego_state.value->vx = 5.0;
  const double a = 1.0;  // [rad] the arc angle of 10 m of route at radius 10 m
  const std::vector<std::array<double, 2>> chords = {
      {140, 0}, {150, 0}, {150 + 10 * std::sin(a), 10 - 10 * std::cos(a)}, {160, 14.3}};
  const std::vector<std::array<double, 2>> world = Along(chords, 2.5, 8);
  ASSERT_EQ(world.size(), 8u);
  auto plan_of = [&](double shift_m) {  // world points shifted shift_m towards (150, 10)
    ModelPlan plan;
    for (const auto& q : world) {
      double dx = 150 - q[0], dy = 10 - q[1];
      const double n = std::max(std::hypot(dx, dy), 1e-9);
      dx = q[0] < 150 ? 0 : dx / n;  // on the straight: towards y = 10
      dy = q[0] < 150 ? 1 : dy / n;
      plan.push_back({q[0] + shift_m * dx - 140.0, q[1] + shift_m * dy, 0.0});
    }
    return plan;
  };
  PlannerParams params;
  StraightModel model;
  model.fixed_plan = plan_of(0.0);
  {
    // the check alone: more than the fixed corridor inside, within the chord allowance
    const RouteWindow w = MakeRouteWindow(*in.route.value->route, 190.0, 60.0);
    std::vector<TimedPose> poses;
    for (size_t k = 0; k < 8; ++k) {
      poses.push_back({model.fixed_plan[k][0], model.fixed_plan[k][1], 0.0, 0.5 * (k + 1.0)});
    }
    const CorridorCheck c = CheckCorridor(poses, *in.ego_state.value, w, params, 10.0);
    EXPECT_GT(c.max_offset_m, params.guard_corridor_m);
    EXPECT_FALSE(c.leaves);
  }
  PlannerOutput out = Plan(in, params, PlannerState(), &model);
  EXPECT_EQ(out.driver, Driver::kModel) << out.reason;
  params.guard_corridor_chords = false;  // the fixed corridor: the guard's
  EXPECT_EQ(Plan(in, params, PlannerState(), &model).driver, Driver::kGuard);
  params.guard_corridor_chords = true;
  model.fixed_plan = plan_of(-1.5);  // wide of the turn
  out = Plan(in, params, PlannerState(), &model);
  EXPECT_EQ(out.driver, Driver::kGuard) << out.reason;
  EXPECT_NE(out.reason.find("leaves the route corridor"), std::string::npos) << out.reason;
  model.fixed_plan = plan_of(3.0);  // far inside: across the turn
  out = Plan(in, params, PlannerState(), &model);
  EXPECT_EQ(out.driver, Driver::kGuard) << out.reason;
}

TEST(GuardTest, FiniteOnDegenerateInputs) {
  const PlannerInputs in = Inputs({});
  PlannerParams p;
  const EgoState ego = *in.ego_state.value;
  // A 2-point route, the ego at its end, objects of zero size, on the ego, far away, duplicated.
  const Route two({Eigen::Vector2d(0, 0), Eigen::Vector2d(1e-3, 0)}, {});
  ObjectList objs;
  for (const object_t& o :
       {Car(1, 0, 0, 0), Car(1, 0, 0, 0), Car(2, 1e6, 1e6, 50, 50), Car(3, 5, 0, -30)}) {
    objs.objects.push_back(ObjectsFromLcm([&] {
                             object_list_t l;
                             l.objects = {o};
                             l.num_objects = 1;
                             return l;
                           }())
                               .objects[0]);
  }
  objs.objects[0].length = objs.objects[0].width = 0.0;
  for (const RouteWindow& w : {MakeRouteWindow(two, 0.0, 1.0), MakeRouteWindow(two, 5.0, 300.0),
                               MakeRouteWindow(*in.route.value->route, 459.0, 100.0)}) {
    for (double v : {0.0, 10.0, 60.0}) {
      EgoState e = ego;
      e.vx = v;
      for (double dest : {-100.0, 0.0, 1e9, std::numeric_limits<double>::infinity()}) {
        const GuardPlan g = PlanGuard(w, 2.0, dest, e, objs, p, kTimes);
        ASSERT_EQ(g.poses.size(), 8u);
        EXPECT_TRUE(AllFinite(g.poses)) << "v " << v << " dest " << dest;
        EXPECT_TRUE(std::isfinite(g.desired_speed_mps));
      }
    }
  }
  EXPECT_TRUE(PlanGuard(MakeRouteWindow(two, 0, 1), 0, 0, ego, {}, p, {}).poses.empty());
  EXPECT_THROW(MakeRouteWindow(two, std::nan(""), 1.0), std::invalid_argument);
  EXPECT_THROW(MakeRouteWindow(two, 0.0, 0.0), std::invalid_argument);
  EgoState bad = ego;
  bad.vx = std::numeric_limits<double>::infinity();
  EXPECT_THROW(PlanGuard(MakeRouteWindow(two, 0, 1), 0, 0, bad, {}, p, kTimes),
               std::invalid_argument);
}

}  // namespace
}  // namespace runtime
}  // namespace sng
