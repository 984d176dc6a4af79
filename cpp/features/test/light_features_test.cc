#include "features/light_features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sng/traffic_light_t.hpp"

namespace sng {
namespace features {
namespace {

// LightColor is the wire's code (the features library does not include the LCM types).
static_assert(static_cast<int>(LightColor::kUnknown) == traffic_light_t::STATE_UNKNOWN);
static_assert(static_cast<int>(LightColor::kRed) == traffic_light_t::STATE_RED);
static_assert(static_cast<int>(LightColor::kYellow) == traffic_light_t::STATE_YELLOW);
static_assert(static_cast<int>(LightColor::kGreen) == traffic_light_t::STATE_GREEN);

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
using Channels = std::array<float, kLightChannels>;
const Channels kNone = {0, 0, 0, 1};

// East along y = 0 from x = 0 to x = 200, a point every metre.
Route Straight() {
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i <= 200; ++i) pts.emplace_back(i, 0.0);
  return Route(pts, {});
}

// East along y = 0 for 100 m, then north along x = 100 for 100 m (a left turn at s = 100 m).
Route LeftTurn() {
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i <= 100; ++i) pts.emplace_back(i, 0.0);
  for (int i = 1; i <= 100; ++i) pts.emplace_back(100.0, i);
  return Route(pts, {});
}

// A nose 4 m ahead of the rear axle (exact in binary) and the default range and lateral limit.
LightFeatureParams Params() {
  LightFeatureParams p;
  p.nose_offset_m = 4.0;
  return p;
}

LightObservation Light(double x, double y, LightColor color) { return {x, y, color}; }

void ExpectChannels(const Channels& got, const Channels& want) {
  for (int c = 0; c < kLightChannels; ++c) EXPECT_FLOAT_EQ(got[c], want[c]) << "channel " << c;
}

TEST(LightFeaturesTest, DefaultNoseIsTheEgoFrontBumper) {
  const LightFeatureParams p;
  EXPECT_DOUBLE_EQ(p.nose_offset_m, vehicle::kEgoVehicle.rear_axle_to_front_m());
  EXPECT_DOUBLE_EQ(p.range_m, 80.0);
  EXPECT_DOUBLE_EQ(p.lateral_m, 2.0);
  EXPECT_NO_THROW(p.Validate());
}

TEST(LightFeaturesTest, RedLightAheadIsOneHotWithItsDistanceFromTheNose) {
  // rear axle at s = 10, nose at 14; the stop line at x = 44, 0.5 m left: 30 m ahead of the nose
  ExpectChannels(LightChannels(Straight(), 10.0, {Light(44, 0.5, LightColor::kRed)}, Params()),
                 {1, 0, 0, 30.0f / 80.0f});
  ExpectChannels(LightChannels(Straight(), 10.0, {Light(44, -0.5, LightColor::kYellow)}, Params()),
                 {0, 1, 0, 30.0f / 80.0f});
  ExpectChannels(LightChannels(Straight(), 10.0, {Light(44, 0, LightColor::kGreen)}, Params()),
                 {0, 0, 1, 30.0f / 80.0f});
  // the default nose (3.7 m): what the contract's example computes
  const LightFeatureParams def;
  ExpectChannels(LightChannels(Straight(), 0.0, {Light(30, 0, LightColor::kRed)}, def),
                 {1, 0, 0, static_cast<float>((30.0 - def.nose_offset_m) / 80.0)});
}

TEST(LightFeaturesTest, LightsAtOrBehindTheNoseDoNotCount) {
  const Route r = Straight();
  for (double x : {5.0, 10.0, 12.0, 14.0}) {  // behind the axle, at it, under the bonnet, nose
    ExpectChannels(LightChannels(r, 10.0, {Light(x, 0, LightColor::kRed)}, Params()), kNone);
  }
  ExpectChannels(LightChannels(r, 10.0, {Light(14.25, 0, LightColor::kRed)}, Params()),
                 {1, 0, 0, 0.25f / 80.0f});
}

TEST(LightFeaturesTest, RangeEndsAtRangeM) {
  const Route r = Straight();
  // nose at 4: a line 80 m ahead counts (ahead_m <= range_m), 80.5 m does not
  ExpectChannels(LightChannels(r, 0.0, {Light(84, 0, LightColor::kRed)}, Params()), {1, 0, 0, 1});
  ExpectChannels(LightChannels(r, 0.0, {Light(84.5, 0, LightColor::kRed)}, Params()), kNone);
  LightFeatureParams p = Params();
  p.range_m = 100.0;
  ExpectChannels(LightChannels(r, 0.0, {Light(84.5, 0, LightColor::kRed)}, p),
                 {1, 0, 0, 80.5f / 100.0f});
}

TEST(LightFeaturesTest, LateralLimitIsInclusiveOnBothSides) {
  const Route r = Straight();
  for (double y : {2.0, -2.0}) {
    ExpectChannels(LightChannels(r, 0.0, {Light(44, y, LightColor::kRed)}, Params()),
                   {1, 0, 0, 0.5f});
  }
  for (double y : {2.01, -2.01, 10.0}) {
    ExpectChannels(LightChannels(r, 0.0, {Light(44, y, LightColor::kRed)}, Params()), kNone);
  }
  LightFeatureParams p = Params();
  p.lateral_m = 3.0;
  ExpectChannels(LightChannels(r, 0.0, {Light(44, -2.5, LightColor::kGreen)}, p), {0, 0, 1, 0.5f});
}

TEST(LightFeaturesTest, NearestOfSeveralWinsWhateverTheListOrder) {
  const Route r = Straight();
  const std::vector<LightObservation> lights = {
      Light(64, 0, LightColor::kGreen), Light(34, 0.3, LightColor::kYellow),
      Light(24, 5.0, LightColor::kRed),  // nearer but beside another road
      Light(2, 0, LightColor::kRed),     // behind
      Light(44, -1, LightColor::kRed)};
  ExpectChannels(LightChannels(r, 0.0, lights, Params()), {0, 1, 0, 30.0f / 80.0f});
  const std::vector<LightObservation> reversed(lights.rbegin(), lights.rend());
  ExpectChannels(LightChannels(r, 0.0, reversed, Params()), {0, 1, 0, 30.0f / 80.0f});
  // duplicates at the same line: the first listed
  ExpectChannels(
      LightChannels(r, 0.0, {Light(44, 0, LightColor::kGreen), Light(44, 0, LightColor::kRed)},
                    Params()),
      {0, 0, 1, 0.5f});
}

TEST(LightFeaturesTest, UnknownAndNonFiniteLightsAreSkipped) {
  const Route r = Straight();
  const LightObservation green = Light(64, 0, LightColor::kGreen);
  const Channels want = {0, 0, 1, 60.0f / 80.0f};
  ExpectChannels(LightChannels(r, 0.0, {Light(24, 0, LightColor::kUnknown), green}, Params()),
                 want);
  for (const auto& [x, y] :
       std::vector<std::pair<double, double>>{{kNaN, 0}, {24, kNaN}, {kInf, 0}, {24, -kInf}}) {
    const Channels c = LightChannels(r, 0.0, {Light(x, y, LightColor::kRed), green}, Params());
    ExpectChannels(c, want);
    for (float v : c) EXPECT_TRUE(std::isfinite(v));
  }
  ExpectChannels(LightChannels(r, 0.0, {Light(24, 0, LightColor::kUnknown)}, Params()), kNone);
  ExpectChannels(LightChannels(r, 0.0, {Light(kNaN, kNaN, LightColor::kRed)}, Params()), kNone);
}

TEST(LightFeaturesTest, EmptyListGivesNoLight) {
  ExpectChannels(LightChannels(Straight(), 0.0, {}, Params()), kNone);
  ExpectChannels(NoLightChannels(), kNone);
}

TEST(LightFeaturesTest, LightsBeforeTheStartOrPastTheEndOfTheRouteDoNotCount) {
  const Route r = Straight();  // x in [0, 200]
  // past the end: the projection is clamped to the last point (it would be 46 m ahead)
  ExpectChannels(LightChannels(r, 150.0, {Light(205, 0, LightColor::kRed)}, Params()), kNone);
  ExpectChannels(LightChannels(r, 150.0, {Light(199, 0, LightColor::kRed)}, Params()),
                 {1, 0, 0, 45.0f / 80.0f});
  // a nose before the route's start (an s_ego < 0 from a caller): clamped to the first point
  ExpectChannels(LightChannels(r, -30.0, {Light(-5, 0, LightColor::kRed)}, Params()), kNone);
  // the ego at the route's end: nothing is ahead
  ExpectChannels(LightChannels(r, 200.0, {Light(199, 0, LightColor::kRed)}, Params()), kNone);
}

TEST(LightFeaturesTest, CurvedRouteMeasuresAlongTheCenterline) {
  const Route r = LeftTurn();
  // rear axle at s = 90, nose at 94; the line at (100.5, 20): s = 120 on the north leg, 0.5 m
  // right of it, 26 m of centerline ahead of the nose (not the 22.6 m straight-line distance)
  ExpectChannels(LightChannels(r, 90.0, {Light(100.5, 20, LightColor::kRed)}, Params()),
                 {1, 0, 0, 26.0f / 80.0f});
  // straight on past the corner (the crossing road, not the route): 20 m from the centerline
  ExpectChannels(LightChannels(r, 90.0, {Light(120, 0.5, LightColor::kRed)}, Params()), kNone);
  // inside the corner, 1.5 m from both legs: the projection onto the first leg (s = 98.5)
  ExpectChannels(LightChannels(r, 90.0, {Light(98.5, 1.5, LightColor::kGreen)}, Params()),
                 {0, 0, 1, 4.5f / 80.0f});
}

TEST(LightFeaturesTest, OnlyTheRouteAheadIsSearchedWhereTheRouteCrossesItself) {
  // East along y = 0 to x = 100 (s 0..100), north to y = 50 (s 150), west to x = 50 (s 200),
  // south along x = 50 to y = -50 (s 300): the route crosses its first leg at (50, 0), s = 250.
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i <= 100; ++i) pts.emplace_back(i, 0.0);
  for (int i = 1; i <= 50; ++i) pts.emplace_back(100.0, i);
  for (int i = 99; i >= 50; --i) pts.emplace_back(i, 50.0);
  for (int i = 49; i >= -50; --i) pts.emplace_back(50.0, i);
  const Route r(pts, {});
  // The line at (51, 0.5): 0.5 m from the first leg (s = 51), 1 m left of the south leg
  // (s = 249.5). Southbound with the rear axle at s = 220 (nose at 224) it is 25.5 m ahead,
  // although the whole route's nearest point is on the first leg, behind.
  ExpectChannels(LightChannels(r, 220.0, {Light(51, 0.5, LightColor::kRed)}, Params()),
                 {1, 0, 0, 25.5f / 80.0f});
  // Eastbound on the first leg at s = 20 (nose at 24) it is 27 m ahead there.
  ExpectChannels(LightChannels(r, 20.0, {Light(51, 0.5, LightColor::kRed)}, Params()),
                 {1, 0, 0, 27.0f / 80.0f});
  // Past the crossing on the first leg (s_ego = 60), the south leg is 190 m ahead: none.
  ExpectChannels(LightChannels(r, 60.0, {Light(51, 0.5, LightColor::kRed)}, Params()), kNone);
}

TEST(LightFeaturesTest, ParamsAndSEgoAreValidatedNamingTheField) {
  struct Case {
    LightFeatureParams p;
    const char* field;
  };
  std::vector<Case> cases;
  for (double v : {0.0, -1.0, 1000.5, kNaN, kInf}) {
    LightFeatureParams p;
    p.range_m = v;
    cases.push_back({p, "light_params.range_m"});
  }
  for (double v : {0.0, -0.5, 20.5, kNaN}) {
    LightFeatureParams p;
    p.lateral_m = v;
    cases.push_back({p, "light_params.lateral_m"});
  }
  for (double v : {-0.1, 20.5, kNaN, -kInf}) {
    LightFeatureParams p;
    p.nose_offset_m = v;
    cases.push_back({p, "light_params.nose_offset_m"});
  }
  for (const Case& c : cases) {
    try {
      c.p.Validate();
      ADD_FAILURE() << c.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
    EXPECT_THROW(LightChannels(Straight(), 0.0, {}, c.p), std::invalid_argument);
  }
  LightFeatureParams edges;
  edges.range_m = 1000.0;
  edges.lateral_m = 20.0;
  edges.nose_offset_m = 0.0;
  EXPECT_NO_THROW(edges.Validate());
  edges.nose_offset_m = 20.0;
  EXPECT_NO_THROW(edges.Validate());
  try {
    LightChannels(Straight(), kNaN, {Light(44, 0, LightColor::kRed)}, Params());
    ADD_FAILURE() << "s_ego NaN accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("s_ego"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace features
}  // namespace sng
