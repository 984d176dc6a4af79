// The guard's light rule (guard.h FirstLightStop, PlanPassesStopLine) alone and inside Plan():
// tables of lights and scenarios with explicit checks.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "runtime/converters.h"
#include "runtime/guard.h"
#include "runtime/planner.h"
#include "runtime/synthetic_scene.h"
#include "runtime/test/scene_inputs.h"
#include "runtime/test/straight_model.h"

namespace sng {
namespace runtime {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kFrontM =
    PlannerParams().ego_rear_axle_to_center_m + 0.5 * PlannerParams().ego_length_m;

TrafficLight Light(int64_t id, LightState state, double x, double y = 0.0, double yaw = 0.0,
                   double width = 3.2) {
  return TrafficLight{id, state, x, y, yaw, width};
}

// The synthetic scene: route east along y = 0 from x = -50 (a left turn at x = 150), the ego at
// the origin (route s = 50) at `ego_vx`, no objects unless given; lights received at now.
PlannerInputs Inputs(const std::vector<TrafficLight>& lights, double ego_vx = 10.0,
                     const std::vector<object_t>& objects = {}) {
  SyntheticScene sc = MakeSyntheticScene(1000, 64, 32, 0);
  sc.ego_state.vx = ego_vx;
  sc.objects.objects = objects;
  sc.objects.num_objects = static_cast<int32_t>(objects.size());
  PlannerInputs in = InputsFromScene(sc, 1000);
  in.traffic_lights.value = TrafficLightList{1000, lights};
  in.traffic_lights.receive_utime = 1000;
  return in;
}

RouteWindow Window(const PlannerInputs& in, double ahead_m = 100.0) {
  return MakeRouteWindow(*in.route.value->route, 50.0, ahead_m);
}

struct LightCase {
  std::string name;
  std::vector<TrafficLight> lights;
  double speed_mps;
  std::optional<int64_t> want_id;  // the light that applies, none when empty
};

TEST(GuardLightsTest, FirstLightStop) {
  // clang-format off
  const std::vector<LightCase> cases = {
      {"no lights", {}, 10, std::nullopt},
      {"red 30 m ahead across the lane", {Light(7, LightState::kRed, 30)}, 10, 7},
      {"green", {Light(7, LightState::kGreen, 30)}, 10, std::nullopt},
      {"unknown", {Light(7, LightState::kUnknown, 30)}, 10, std::nullopt},
      {"red for the opposite direction", {Light(7, LightState::kRed, 30, 0, M_PI)}, 10,
       std::nullopt},
      {"red for the crossing road", {Light(7, LightState::kRed, 30, 0, M_PI / 2)}, 10,
       std::nullopt},
      {"red 40 deg off the route's direction", {Light(7, LightState::kRed, 30, 0, 0.7)}, 10, 7},
      {"red of the lane beside (3.2 m left)", {Light(7, LightState::kRed, 30, 3.2)}, 10,
       std::nullopt},
      {"red 2.0 m off the centerline: within half its width + 0.5 m",
       {Light(7, LightState::kRed, 30, 2.0)}, 10, 7},
      {"red behind the nose", {Light(7, LightState::kRed, kFrontM - 0.1)}, 10, std::nullopt},
      {"red just ahead of the nose", {Light(7, LightState::kRed, kFrontM + 0.1)}, 10, 7},
      {"red beyond the window", {Light(7, LightState::kRed, 120)}, 10, std::nullopt},
      {"red behind the ego", {Light(7, LightState::kRed, -5)}, 10, std::nullopt},
      // stopping from 10 m/s at 3 m/s^2 takes 16.7 m, the nose stops 1 m before the line
      {"yellow 40 m ahead: can stop", {Light(7, LightState::kYellow, 40)}, 10, 7},
      {"yellow 15 m ahead at 10 m/s: goes on", {Light(7, LightState::kYellow, 15)}, 10,
       std::nullopt},
      {"yellow 15 m ahead at 5 m/s: stops", {Light(7, LightState::kYellow, 15)}, 5, 7},
      {"two reds: the nearer", {Light(8, LightState::kRed, 60), Light(9, LightState::kRed, 30)},
       10, 9},
      {"the same red twice", {Light(9, LightState::kRed, 30), Light(9, LightState::kRed, 30)},
       10, 9},
      {"a green before a red: the red", {Light(8, LightState::kGreen, 20),
                                         Light(9, LightState::kRed, 30)}, 10, 9},
      {"NaN fields are skipped", {Light(8, LightState::kRed, kNaN),
                                  Light(9, LightState::kRed, 30, 0, kNaN),
                                  Light(10, LightState::kRed, 30, 0, 0, kNaN)}, 10, std::nullopt},
  };
  // clang-format on
  const PlannerInputs in = Inputs({});
  const RouteWindow w = Window(in);
  for (const LightCase& c : cases) {
    SCOPED_TRACE(c.name);
    const std::optional<LightStop> stop =
        FirstLightStop(w, TrafficLightList{0, c.lights}, c.speed_mps, PlannerParams());
    ASSERT_EQ(stop.has_value(), c.want_id.has_value());
    if (!stop) continue;
    EXPECT_EQ(stop->light_id, *c.want_id);
    double x = 0;
    for (const TrafficLight& l : c.lights) {
      if (l.id == *c.want_id) x = l.x;
    }
    EXPECT_NEAR(stop->s, 50.0 + x, 1e-6);
    EXPECT_NEAR(stop->ahead_m, x - kFrontM, 1e-6);
  }
}

TEST(GuardLightsTest, PlanPassesStopLine) {
  const PlannerInputs in = Inputs({});
  const RouteWindow w = Window(in);
  const EgoState& ego = *in.ego_state.value;
  const PlannerParams p;
  std::vector<TimedPose> plan;  // straight at 10 m/s: the last rear axle at 40 m
  for (int k = 1; k <= 8; ++k) plan.push_back({5.0 * k, 0, 0, 0.5 * k});
  EXPECT_TRUE(PlanPassesStopLine(plan, ego, w, 50.0 + 40.0, p));  // the nose's 43.9
  EXPECT_TRUE(PlanPassesStopLine(plan, ego, w, 50.0 + 40.0 + kFrontM - 0.01, p));
  EXPECT_FALSE(PlanPassesStopLine(plan, ego, w, 50.0 + 40.0 + kFrontM + 0.01, p));
  EXPECT_FALSE(PlanPassesStopLine({}, ego, w, 60.0, p));
  std::vector<TimedPose> one = {{1.0, 0, 0, 0.5}};
  EXPECT_FALSE(PlanPassesStopLine(one, ego, w, 50.0 + 10.0, p));
  one[0].x = kNaN;
  EXPECT_TRUE(PlanPassesStopLine(one, ego, w, 50.0 + 10.0, p));
}

using Check = std::function<void(const PlannerOutput&)>;

Check Driven(Driver d, const std::string& reason_start) {
  return [d, reason_start](const PlannerOutput& out) {
    EXPECT_TRUE(out.valid) << out.reason;
    EXPECT_EQ(out.driver, d) << DriverName(out.driver) << ": " << out.reason;
    EXPECT_EQ(out.reason.rfind(reason_start, 0), 0u) << out.reason;
  };
}
Check ReasonHas(const std::string& text) {
  return [text](const PlannerOutput& out) {
    EXPECT_NE(out.reason.find(text), std::string::npos) << out.reason;
  };
}
// The plan's nose stays before the stop line at x = `line_x` [m] (with the 1 m margin).
Check StopsBefore(double line_x) {
  return [line_x](const PlannerOutput& out) {
    ASSERT_EQ(out.poses.size(), 8u);
    for (const TimedPose& q : out.poses) EXPECT_LE(q.x + kFrontM, line_x - 1.0 + 1e-6) << q.t;
    for (size_t k = 1; k < out.poses.size(); ++k) EXPECT_GE(out.poses[k].x, out.poses[k - 1].x);
  };
}

struct Scenario {
  std::string name;
  std::vector<TrafficLight> lights;
  std::vector<Check> checks;
  bool guard = true;
  bool guard_lights = true;
  int64_t lights_age_us = 0;  // how long before now the light list arrived
  bool lights_rejected = false;
  std::vector<object_t> objects;
};

object_t StoppedCar(int64_t id, double x) {
  object_t o{};
  o.id = id;
  o.object_class = object_t::CLASS_VEHICLE;
  o.x = x;
  o.length = 4.5;
  o.width = 1.9;
  o.height = 1.5;
  return o;
}

TEST(GuardLightsTest, PlanScenarios) {
  std::vector<Scenario> scenarios;
  auto add = [&scenarios](const std::string& name, const std::vector<TrafficLight>& lights,
                          const std::vector<Check>& checks) -> Scenario& {
    scenarios.emplace_back();
    scenarios.back().name = name;
    scenarios.back().lights = lights;
    scenarios.back().checks = checks;
    return scenarios.back();
  };
  const std::vector<TrafficLight> red30 = {Light(7, LightState::kRed, 30)};
  add("red 30 m ahead, the model drives on at 10 m/s: the guard stops before the line", red30,
      {Driven(Driver::kGuard, "guard: red light: model plan passes the stop line of light 7"),
       ReasonHas("stopping for red light 7"), StopsBefore(30)});
  add("yellow 40 m ahead: the guard stops (it can, at 3 m/s^2)",
      {Light(7, LightState::kYellow, 40)},
      {Driven(Driver::kGuard, "guard: yellow light: model plan passes"), StopsBefore(40)});
  add("yellow 12 m ahead at 10 m/s: too close, the model goes on",
      {Light(7, LightState::kYellow, 12)}, {Driven(Driver::kModel, "")});
  add("red 60 m ahead: the model's plan ends before it, the model drives",
      {Light(7, LightState::kRed, 60)}, {Driven(Driver::kModel, "")});
  add("green 30 m ahead: the model drives", {Light(7, LightState::kGreen, 30)},
      {Driven(Driver::kModel, "")});
  add("guard off (the model alone): no light rule", red30, {Driven(Driver::kModel, "")}).guard =
      false;
  add("guard_lights off: no light rule", red30, {Driven(Driver::kModel, "")}).guard_lights = false;
  add("a light list 301 ms old is no light information", red30, {Driven(Driver::kModel, "")})
      .lights_age_us = 301000;
  add("a light list 299 ms old applies", red30, {Driven(Driver::kGuard, "guard: red light")})
      .lights_age_us = 299000;
  add("a rejected light list is no light information", red30, {Driven(Driver::kModel, "")})
      .lights_rejected = true;
  add("a stopped car beyond a red light: the guard drives for the car, stops at the light", red30,
      {Driven(Driver::kGuard, "guard: model plan collides with object 100"),
       ReasonHas("stopping for red light 7"), StopsBefore(30)})
      .objects = {StoppedCar(100, 45)};
  for (const Scenario& sc : scenarios) {
    SCOPED_TRACE(sc.name);
    StraightModel m;
    PlannerParams params;
    params.guard_enabled = sc.guard;
    params.guard_lights = sc.guard_lights;
    PlannerInputs in = Inputs(sc.lights, 10.0, sc.objects);
    in.now_utime += sc.lights_age_us;
    in.ego_state.receive_utime = in.route.receive_utime = in.image.receive_utime =
        in.objects.receive_utime = in.now_utime;
    if (sc.lights_rejected) {
      in.traffic_lights.value.reset();
      in.traffic_lights.error = "traffic_lights[0].x: not finite (nan)";
    }
    const PlannerOutput out = Plan(in, params, PlannerState(), &m);
    for (const Check& check : sc.checks) check(out);
  }
}

TEST(GuardLightsTest, HoldMissedLights) {
  const TrafficLight red = Light(7, LightState::kRed, 30),
                     yellow = Light(8, LightState::kYellow, 50);
  const TrafficLight green7 = Light(7, LightState::kGreen, 30);
  std::vector<HeldLight> held;
  auto ids = [](const TrafficLightList& l) {
    std::vector<std::pair<int64_t, LightState>> v;
    for (const TrafficLight& t : l.lights) v.emplace_back(t.id, t.state);
    return v;
  };
  using V = std::vector<std::pair<int64_t, LightState>>;
  // seen red and yellow at t = 0 s
  EXPECT_EQ(ids(HoldMissedLights({0, {red, yellow, Light(9, LightState::kGreen, 70)}}, 0, {}, 0,
                                 1000, &held)),
            (V{{7, LightState::kRed}, {8, LightState::kYellow}, {9, LightState::kGreen}}));
  ASSERT_EQ(held.size(), 2u);  // green is not held
  // 0.6 s later a list without them: both held (missed recognition)
  std::vector<HeldLight> next;
  EXPECT_EQ(ids(HoldMissedLights({0, {}}, 600000, held, 600000, 1000, &next)),
            (V{{7, LightState::kRed}, {8, LightState::kYellow}}));
  EXPECT_EQ(next.size(), 2u);
  EXPECT_EQ(next[0].seen_utime, 0);  // kept with the time it was last seen
  // 1.0 s after they were seen: still; 1.01 s: gone
  EXPECT_EQ(HoldMissedLights({0, {}}, 1000000, next, 1000000, 1000, nullptr).lights.size(), 2u);
  std::vector<HeldLight> after;
  EXPECT_TRUE(HoldMissedLights({0, {}}, 1010000, next, 1010000, 1000, &after).lights.empty());
  EXPECT_TRUE(after.empty());
  // the list shows light 7 green: no red 7 held beside it; 8 still held
  EXPECT_EQ(ids(HoldMissedLights({0, {green7}}, 500000, held, 500000, 1000, &next)),
            (V{{7, LightState::kGreen}, {8, LightState::kYellow}}));
  // a late list (0.5 s older than the one that had them): held; 1.01 s older: gone
  EXPECT_EQ(HoldMissedLights({0, {}}, -500000, held, -500000, 1000, nullptr).lights.size(), 2u);
  EXPECT_TRUE(HoldMissedLights({0, {}}, -1010000, held, -1010000, 1000, nullptr).lights.empty());
  // hold 0: the list alone
  EXPECT_TRUE(HoldMissedLights({0, {}}, 1, held, 1, 0, &next).lights.empty());
  EXPECT_TRUE(next.empty());
}

// A red light missed by recognition for one list keeps the guard stopped; once it has been
// missing longer than guard_light_hold_ms, or shows green, the model drives.
TEST(GuardLightsTest, AMissedRedLightIsHeld) {
  StraightModel m;
  const PlannerParams params;
  PlannerInputs in = Inputs({Light(7, LightState::kRed, 30)});
  PlannerOutput out = Plan(in, params, PlannerState(), &m);
  ASSERT_EQ(out.driver, Driver::kGuard) << out.reason;
  auto later = [&](int64_t dt_us, const std::vector<TrafficLight>& lights) {
    PlannerInputs next = Inputs(lights);
    next.now_utime = in.now_utime + dt_us;
    next.ego_state.receive_utime = next.route.receive_utime = next.image.receive_utime =
        next.objects.receive_utime = next.traffic_lights.receive_utime = next.now_utime;
    next.traffic_lights.value->utime = in.traffic_lights.value->utime + dt_us;  // its own clock
    return Plan(next, params, out.next_state, &m);
  };
  const PlannerOutput missed = later(500000, {});
  EXPECT_EQ(missed.driver, Driver::kGuard) << missed.reason;
  EXPECT_NE(missed.reason.find("red light: model plan passes the stop line of light 7"),
            std::string::npos)
      << missed.reason;
  out = missed;  // the held light keeps its first sighting's time
  EXPECT_EQ(later(1100000, {}).driver, Driver::kModel);
  EXPECT_EQ(later(500000, {Light(7, LightState::kGreen, 30)}).driver, Driver::kModel);
}

TEST(GuardLightsTest, ConvertersRejectBadLightsNamingTheField) {
  traffic_light_list_t m;
  m.utime = 5;
  traffic_light_t l{};
  l.id = 3;
  l.state = traffic_light_t::STATE_RED;
  l.x = 10;
  l.y = -2;
  l.yaw = 0.5;
  l.width = 3.2;
  m.lights = {l};
  m.num_lights = 1;
  const TrafficLightList ok = TrafficLightsFromLcm(m);
  ASSERT_EQ(ok.lights.size(), 1u);
  EXPECT_EQ(ok.utime, 5);
  EXPECT_EQ(ok.lights[0].state, LightState::kRed);
  EXPECT_EQ(ok.lights[0].width, 3.2);
  m.num_lights = 0;
  m.lights.clear();
  EXPECT_TRUE(TrafficLightsFromLcm(m).lights.empty());
  auto expect = [](traffic_light_list_t bad, const std::string& what,
                   const PlannerParams& limits = PlannerParams()) {
    try {
      TrafficLightsFromLcm(bad, limits);
      ADD_FAILURE() << "no exception, expected " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  auto with = [&](const std::function<void(traffic_light_t*)>& f) {
    traffic_light_list_t b;
    b.lights = {l, l};
    f(&b.lights[1]);
    b.num_lights = 2;
    return b;
  };
  expect(with([](traffic_light_t* t) { t->x = kNaN; }), "traffic_lights[1].x: not finite (nan)");
  expect(with([](traffic_light_t* t) { t->y = INFINITY; }),
         "traffic_lights[1].y: not finite (inf)");
  expect(with([](traffic_light_t* t) { t->yaw = kNaN; }), "traffic_lights[1].yaw: not finite");
  expect(with([](traffic_light_t* t) { t->width = kNaN; }), "traffic_lights[1].width: not finite");
  expect(with([](traffic_light_t* t) { t->width = 0; }), "traffic_lights[1].width: must be > 0");
  expect(with([](traffic_light_t* t) { t->x = 1e9; }), "traffic_lights[1].x: 1e+09 m outside");
  expect(with([](traffic_light_t* t) { t->state = 4; }),
         "traffic_lights[1].state: unknown value 4");
  expect(with([](traffic_light_t* t) { t->state = -1; }), "traffic_lights[1].state: unknown");
  traffic_light_list_t count = with([](traffic_light_t*) {});
  count.num_lights = 3;
  expect(count, "traffic_lights.num_lights: declared 3, got 2");
  PlannerParams one;
  one.max_traffic_lights = 1;
  expect(with([](traffic_light_t*) {}), "exceeds max_traffic_lights 1", one);
}

}  // namespace
}  // namespace runtime
}  // namespace sng
