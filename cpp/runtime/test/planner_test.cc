#include "runtime/planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "features/plan_smoothing.h"
#include "runtime/converters.h"
#include "runtime/synthetic_scene.h"
#include "runtime/test/scene_inputs.h"
#include "runtime/test/straight_model.h"

namespace sng {
namespace runtime {
namespace {

PlannerInputs Inputs(const SyntheticScene& sc, int64_t now) { return InputsFromScene(sc, now); }

TEST(PlannerTest, PlansWithEveryInput) {
  StraightModel model;
  const auto sc = MakeSyntheticScene(1000, 64, 32, 8);
  const PlannerOutput out = Plan(Inputs(sc, 1000), PlannerParams(), PlannerState(), &model);
  EXPECT_EQ(out.status, PlanStatus::kOk) << out.reason;
  EXPECT_TRUE(out.valid);
  ASSERT_EQ(out.poses.size(), 8u);
  EXPECT_DOUBLE_EQ(out.poses[7].x, 40.0);
  EXPECT_DOUBLE_EQ(out.poses[7].t, 4.0);
  EXPECT_TRUE(out.sng_valid);
  EXPECT_EQ(out.sng.tbt.current_action, Action::kTurnLeft);
  // The model saw the SNG, the image and the ego state.
  EXPECT_EQ(model.last.path.size(), 8u);
  EXPECT_NEAR(model.last.path[0], 10.0, 1e-5);
  EXPECT_EQ(model.last.path_mask, (std::vector<float>{1, 1, 1, 1}));
  EXPECT_EQ(model.last.image.size(), 3u * 16 * 8);
  EXPECT_EQ(model.last.tbt_ids[0], 2);
  EXPECT_EQ(model.last.ego[0], 10.0f);
  EXPECT_EQ(model.last.command, static_cast<int64_t>(Command::kForward));
  EXPECT_EQ(out.next_state.route_id, 1);
  ASSERT_TRUE(out.next_state.last_s.has_value());
  EXPECT_NEAR(*out.next_state.last_s, 50.0, 1e-6);
  for (const char* stage : {"sng", "preprocess", "tokenize", "model", "collision"}) {
    EXPECT_TRUE(std::any_of(out.stages.begin(), out.stages.end(), [&](const StageTime& s) {
      return s.name == stage;
    })) << stage;
  }
}

TEST(PlannerTest, TheModelsPlanIsSmoothedAsTheFeatureLibrarySmoothsIt) {
  const auto sc = MakeSyntheticScene(1000, 64, 32, 8);
  StraightModel model;
  for (size_t k = 0; k < 8; ++k) {  // 10 m/s ahead with 0.1 m of jitter across and in yaw
    const double t = 0.5 * (k + 1.0);
    model.fixed_plan.push_back({10.0 * t, k % 2 ? -0.1 : 0.1, k % 2 ? -0.05 : 0.05});
  }
  const features::PlanSmoothing want =
      features::SmoothPlan(model.fixed_plan, PlanTimes(8), 10.0, 0.0);
  ASSERT_TRUE(want.smoothed) << want.why_not;
  PlannerParams params;
  PlannerOutput out = Plan(Inputs(sc, 1000), params, PlannerState(), &model);
  ASSERT_EQ(out.driver, Driver::kModel) << out.reason;
  ASSERT_EQ(out.poses.size(), 8u);
  for (size_t k = 0; k < 8; ++k) {
    EXPECT_DOUBLE_EQ(out.poses[k].x, want.poses[k][0]);
    EXPECT_DOUBLE_EQ(out.poses[k].y, want.poses[k][1]);
    EXPECT_DOUBLE_EQ(out.poses[k].yaw, want.poses[k][2]);
    EXPECT_LT(std::fabs(out.poses[k].y), 0.1);  // the jitter is smaller
  }
  params.smooth_model_plan = false;  // the model's own poses
  out = Plan(Inputs(sc, 1000), params, PlannerState(), &model);
  ASSERT_EQ(out.driver, Driver::kModel) << out.reason;
  for (size_t k = 0; k < 8; ++k) EXPECT_DOUBLE_EQ(out.poses[k].y, model.fixed_plan[k][1]);
}

TEST(PlannerTest, MissingStaleAndRejectedInputs) {
  StraightModel model;
  const auto sc = MakeSyntheticScene(1000, 64, 32, 0);
  PlannerParams params;
  {
    PlannerInputs in;
    in.now_utime = 5;
    const PlannerOutput out = Plan(in, params, {}, &model);
    EXPECT_EQ(out.status, PlanStatus::kStaleInput);
    EXPECT_NE(out.reason.find("no ego_state received on EGO_STATE"), std::string::npos);
    EXPECT_TRUE(out.poses.empty());
  }
  {
    PlannerInputs in = Inputs(sc, 1000);
    in.now_utime = 1000 + 250000;  // 250 ms later: ego (max 200) is stale
    const PlannerOutput out = Plan(in, params, {}, &model);
    EXPECT_EQ(out.status, PlanStatus::kStaleInput);
    EXPECT_NE(out.reason.find("ego_state is stale: 250.0 ms old (max 200.0)"), std::string::npos)
        << out.reason;
    EXPECT_FALSE(out.valid);
  }
  {
    PlannerInputs in = Inputs(sc, 1000);
    in.image.value.reset();
    in.image.error = "image.encoding: unknown encoding 9";
    const PlannerOutput out = Plan(in, params, {}, &model);
    EXPECT_EQ(out.status, PlanStatus::kInvalidInput);
    EXPECT_EQ(out.reason, "image rejected: image.encoding: unknown encoding 9");
    // A known ego: the invalid output still carries a stopping plan.
    ASSERT_EQ(out.poses.size(), 8u);
    EXPECT_NEAR(out.poses.back().x, 10.0 * 10.0 / (2 * 3.0), 1e-9);
  }
  {
    PlannerInputs in = Inputs(sc, 1000);
    in.route = {};
    EXPECT_EQ(Plan(in, params, {}, &model).status, PlanStatus::kNoRoute);
    in.objects = {};
    params.require_objects = false;
    in.route = Inputs(sc, 1000).route;
    EXPECT_EQ(Plan(in, params, {}, &model).status, PlanStatus::kOk);
  }
}

TEST(PlannerTest, OffRouteAndModelErrors) {
  StraightModel model;
  auto sc = MakeSyntheticScene(1000, 64, 32, 0);
  sc.ego_state.y = 40.0;
  EXPECT_EQ(Plan(Inputs(sc, 1000), {}, {}, &model).status, PlanStatus::kOffRoute);
  sc = MakeSyntheticScene(1000, 64, 32, 0);
  model.fail = true;
  const PlannerOutput fail = Plan(Inputs(sc, 1000), {}, {}, &model);
  EXPECT_EQ(fail.status, PlanStatus::kModelError);
  EXPECT_NE(fail.reason.find("boom"), std::string::npos);
  model.fail = false;
  model.nan = true;
  const PlannerOutput nan = Plan(Inputs(sc, 1000), {}, {}, &model);
  EXPECT_EQ(nan.status, PlanStatus::kModelError);
  EXPECT_NE(nan.reason.find("not finite at pose 3"), std::string::npos);
}

TEST(PlannerTest, StoppedCarAheadGivesFallbackBraking) {
  StraightModel model;
  auto sc = MakeSyntheticScene(1000, 64, 32, 1);
  object_t& car = sc.objects.objects[0];
  car.x = 30.0;  // in the lane, stopped
  car.y = 0.0;
  PlannerParams no_guard;  // the model alone: braking along its path (guard_test.cc: the guard)
  no_guard.guard_enabled = false;
  const PlannerOutput out = Plan(Inputs(sc, 1000), no_guard, {}, &model);
  EXPECT_EQ(out.status, PlanStatus::kFallbackBrake);
  EXPECT_TRUE(out.valid);
  ASSERT_TRUE(out.collision_object_id.has_value());
  EXPECT_EQ(*out.collision_object_id, 100);
  EXPECT_NE(out.reason.find("comfortable braking at 3.0 m/s^2"), std::string::npos) << out.reason;
  EXPECT_NEAR(out.poses.back().x, 100.0 / 6.0, 1e-9);

  car.x = 14.0;  // too close for comfortable braking
  const PlannerOutput hard = Plan(Inputs(sc, 1000), no_guard, {}, &model);
  EXPECT_EQ(hard.status, PlanStatus::kFallbackBrake);
  EXPECT_NE(hard.reason.find("emergency braking at 8.0 m/s^2"), std::string::npos) << hard.reason;
  EXPECT_NEAR(hard.poses.back().x, 100.0 / 16.0, 1e-9);

  car.x = 20.0;
  car.vx = 10.0;  // moving away at the ego's speed: no conflict
  EXPECT_EQ(Plan(Inputs(sc, 1000), no_guard, {}, &model).status, PlanStatus::kOk);
}

TEST(PlannerTest, NarrowCameraIsRequiredAndFedOnlyWhenTheModelReadsIt) {
  const SyntheticScene sc = MakeSyntheticScene(1000);
  StraightModel front_only;
  PlannerOutput out = Plan(Inputs(sc, 1000), PlannerParams(), PlannerState(), &front_only);
  EXPECT_EQ(out.status, PlanStatus::kOk);
  EXPECT_TRUE(front_only.last.image_front_narrow.empty());

  StraightModel narrow;
  narrow.ReadFrontNarrow();
  PlannerInputs in = Inputs(sc, 1000);
  out = Plan(in, PlannerParams(), PlannerState(), &narrow);
  EXPECT_FALSE(out.valid);
  EXPECT_EQ(out.status, PlanStatus::kStaleInput);
  EXPECT_NE(out.reason.find("no image_front_narrow received on CAMERA_FRONT_NARROW"),
            std::string::npos)
      << out.reason;

  in.image_front_narrow = in.image;
  out = Plan(in, PlannerParams(), PlannerState(), &narrow);
  EXPECT_EQ(out.status, PlanStatus::kOk) << out.reason;
  ASSERT_EQ(narrow.last.image_front_narrow.size(), 3u * 16 * 8);
  EXPECT_EQ(narrow.last.image_front_narrow, narrow.last.image);  // same picture, same input
}

// The synthetic scene's route runs east along y = 0 from x = -50; the ego's rear axle is at the
// origin (route s = 50).
TrafficLight RouteLight(int64_t id, LightState state, double x, double y = 0.0) {
  return TrafficLight{id, state, x, y, 0.0, 3.2};
}

TEST(PlannerTest, LightChannelsAreFedOnlyToAModelThatReadsThem) {
  const SyntheticScene sc = MakeSyntheticScene(1000);
  const double nose_m = features::LightFeatureParams().nose_offset_m;
  PlannerInputs in = Inputs(sc, 1000);
  in.traffic_lights.value = TrafficLightList{1000, {RouteLight(7, LightState::kRed, 30.0)}};
  in.traffic_lights.receive_utime = 1000;

  StraightModel plain;
  EXPECT_TRUE(Plan(in, PlannerParams(), PlannerState(), &plain).sng_valid);
  EXPECT_TRUE(plain.last.lights.empty());  // no new input for a model that does not read it

  StraightModel reads;
  reads.ReadLights();
  Plan(in, PlannerParams(), PlannerState(), &reads);
  // the red light 30 m ahead of the rear axle: one-hot red, (30 - nose) / 80 from the nose
  ASSERT_EQ(reads.last.lights.size(), 4u);
  EXPECT_EQ(reads.last.lights,
            (std::vector<float>{1, 0, 0, static_cast<float>((30.0 - nose_m) / 80.0)}));
  // green, and a red one of the lane beside (3.2 m left): green
  in.traffic_lights.value->lights = {RouteLight(8, LightState::kGreen, 45.0),
                                     RouteLight(9, LightState::kRed, 20.0, 3.2)};
  Plan(in, PlannerParams(), PlannerState(), &reads);
  EXPECT_EQ(reads.last.lights,
            (std::vector<float>{0, 0, 1, static_cast<float>((45.0 - nose_m) / 80.0)}));
  // the model's "lights" parameters: a 40 m range does not reach the line 45 m ahead
  StraightModel short_range;
  features::LightFeatureParams p;
  p.range_m = 40.0;
  short_range.ReadLights(p);
  Plan(in, PlannerParams(), PlannerState(), &short_range);
  EXPECT_EQ(short_range.last.lights, (std::vector<float>{0, 0, 0, 1}));
}

TEST(PlannerTest, LightChannelsSeeTheGuardsLightList) {
  constexpr int64_t kNow = 10'000'000;  // [us]
  const SyntheticScene sc = MakeSyntheticScene(kNow);
  const double nose_m = features::LightFeatureParams().nose_offset_m;
  const std::vector<float> none = {0, 0, 0, 1};
  const std::vector<float> red30 = {1, 0, 0, static_cast<float>((30.0 - nose_m) / 80.0)};
  const PlannerParams params;
  StraightModel reads;
  reads.ReadLights();
  PlannerInputs in = Inputs(sc, kNow);
  // no light list received: no light ahead, and the cycle plans as without the input
  PlannerOutput out = Plan(in, params, PlannerState(), &reads);
  EXPECT_EQ(out.status, PlanStatus::kOk) << out.reason;
  EXPECT_EQ(reads.last.lights, none);
  // a fresh list
  in.traffic_lights.value = TrafficLightList{kNow, {RouteLight(7, LightState::kRed, 30.0)}};
  in.traffic_lights.receive_utime = kNow;
  Plan(in, params, PlannerState(), &reads);
  EXPECT_EQ(reads.last.lights, red30);
  // a stale list is no light information
  in.traffic_lights.receive_utime =
      kNow - static_cast<int64_t>(params.max_traffic_lights_age_ms * 1e3) - 1000;
  Plan(in, params, PlannerState(), &reads);
  EXPECT_EQ(reads.last.lights, none);
  // a rejected list likewise
  in.traffic_lights.receive_utime = kNow;
  in.traffic_lights.value.reset();
  in.traffic_lights.error = "bad";
  Plan(in, params, PlannerState(), &reads);
  EXPECT_EQ(reads.last.lights, none);
  // a red light recognition missed this cycle is held (HoldMissedLights), as for the guard
  in.traffic_lights.value = TrafficLightList{kNow, {}};
  in.traffic_lights.error.clear();
  PlannerState state;
  state.held_lights = {HeldLight{RouteLight(7, LightState::kRed, 30.0), kNow - 100'000}};
  out = Plan(in, params, state, &reads);
  EXPECT_EQ(reads.last.lights, red30);
  ASSERT_TRUE(out.light_stop.has_value());  // the guard's rule saw the same light
  EXPECT_EQ(out.light_stop->light_id, 7);
  // held longer than guard_light_hold_ms: gone
  state.held_lights[0].seen_utime =
      kNow - static_cast<int64_t>(params.guard_light_hold_ms * 1e3) - 1000;
  Plan(in, params, state, &reads);
  EXPECT_EQ(reads.last.lights, none);
  // timed on the lists' utime, not on the planner's clock (a simulation or a replay runs on its
  // own): the light was seen 0.5 s of list time ago, 5.5 s of planner time: held
  in.traffic_lights.value->utime = kNow - 5'000'000;
  state.held_lights[0].seen_utime = kNow - 5'500'000;
  Plan(in, params, state, &reads);
  EXPECT_EQ(reads.last.lights, red30);
  // 1.5 s of list time ago (the planner's clock says 3.5 s ahead): gone
  in.traffic_lights.value->utime = kNow + 5'000'000;
  state.held_lights[0].seen_utime = kNow + 3'500'000;
  Plan(in, params, state, &reads);
  EXPECT_EQ(reads.last.lights, none);
  // a late list, 0.5 s older than the one that last had the light: held
  state.held_lights[0].seen_utime = kNow + 5'500'000;
  Plan(in, params, state, &reads);
  EXPECT_EQ(reads.last.lights, red30);
}

TEST(PlannerTest, MissedLightsAreHeldForTheModelWithTheGuardOff) {
  constexpr int64_t kNow = 10'000'000;  // [us]
  const SyntheticScene sc = MakeSyntheticScene(kNow);
  const double nose_m = features::LightFeatureParams().nose_offset_m;
  const std::vector<float> red30 = {1, 0, 0, static_cast<float>((30.0 - nose_m) / 80.0)};
  PlannerParams params;
  params.guard_enabled = false;  // the model alone (node_noguard): still a car's light tracking
  StraightModel reads;
  reads.ReadLights();
  PlannerInputs in = Inputs(sc, kNow);
  in.traffic_lights.value = TrafficLightList{kNow, {RouteLight(7, LightState::kRed, 30.0)}};
  in.traffic_lights.receive_utime = kNow;
  PlannerOutput first = Plan(in, params, PlannerState(), &reads);
  EXPECT_EQ(reads.last.lights, red30);
  ASSERT_EQ(first.next_state.held_lights.size(), 1u);  // held although the guard is off
  EXPECT_FALSE(first.light_stop.has_value());          // and no light rule without the guard
  // the next list misses it: the model still sees the red light
  in.now_utime = in.traffic_lights.receive_utime = kNow + 100'000;
  in.traffic_lights.value = TrafficLightList{kNow + 100'000, {}};
  Plan(in, params, first.next_state, &reads);
  EXPECT_EQ(reads.last.lights, red30);
}

}  // namespace
}  // namespace runtime
}  // namespace sng
