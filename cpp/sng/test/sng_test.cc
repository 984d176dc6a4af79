#include "sng/sng.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.h"

namespace sng {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(SngTest, ComposesTheParts) {
  const Route route(test::StraightPoints(300, 2),
                    {{135, Action::kTurnLeft, Hint::kEnterLeftTurnLane, 0},
                     {250, Action::kTurnRight, Hint::kNone, 0}});
  const SngParams params;
  const Sng sng = ComputeSng(route, {100, 0.5, 0.05}, 8.0, 99.0, params);
  EXPECT_NEAR(sng.localization.s, 100, 1e-12);
  EXPECT_NEAR(sng.localization.lateral_offset, 0.5, 1e-12);
  ASSERT_EQ(sng.path.points.size(), 4u);
  EXPECT_EQ(sng.path.spacing_m, 10.0);
  EXPECT_EQ(sng.tbt.current_action, Action::kTurnLeft);
  EXPECT_NEAR(sng.tbt.distance_m, 35, 1e-12);
  EXPECT_EQ(sng.text, "In 35 m (4 s), enter the left turn lane and turn left. Then turn right.");
  // Route point 20 m ahead in the ego frame: y = -20 sin(0.05) - 0.5 cos(0.05) = -1.5 m.
  EXPECT_EQ(sng.command, Command::kForward);
}

TEST(SngTest, NoiseOnlyWhenEnabled) {
  const Route route(test::StraightPoints(300, 2), {});
  SngParams params;
  const Sng clean = ComputeSng(route, {100, 0, 0}, 8.0, {}, params, 5);
  const Sng clean2 = ComputeSng(route, {100, 0, 0}, 8.0, {}, params, 6);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(clean.path.points[i], clean2.path.points[i]);
  params.noise.enabled = true;
  const Sng noisy = ComputeSng(route, {100, 0, 0}, 8.0, {}, params, 5);
  const Sng noisy2 = ComputeSng(route, {100, 0, 0}, 8.0, {}, params, 5);
  EXPECT_NE(noisy.path.points[0], clean.path.points[0]);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(noisy.path.points[i], noisy2.path.points[i]);
  EXPECT_EQ(noisy.text, clean.text);  // TBT is not noised
}

TEST(SngTest, RejectsBadInput) {
  const Route route(test::StraightPoints(50), {});
  SngParams params;
  EXPECT_THROW(ComputeSng(route, {0, 0, 0}, kNaN, {}, params), std::invalid_argument);
  EXPECT_THROW(ComputeSng(route, {0, 0, kNaN}, 1, {}, params), std::invalid_argument);
  params.num_points = 0;
  EXPECT_THROW(ComputeSng(route, {0, 0, 0}, 1, {}, params), std::invalid_argument);
}

TEST(SngParamsTest, ValidateNamesEachField) {
  struct Case {
    void (*set)(SngParams&);
    const char* message;
  };
  const std::vector<Case> cases = {
      {[](SngParams& p) { p.num_points = 0; }, "params.num_points: 0 is not in [1, 1000]"},
      {[](SngParams& p) { p.spacing_m = kNaN; }, "params.spacing_m: nan must be finite and > 0"},
      {[](SngParams& p) { p.off_route_threshold_m = 0; },
       "params.off_route_threshold_m: 0 must be finite and > 0"},
      {[](SngParams& p) { p.speed_floor_mps = -1; },
       "params.speed_floor_mps: -1 must be finite and > 0"},
      {[](SngParams& p) { p.search_back_m = kNaN; },
       "params.search_back_m: nan must be finite and >= 0"},
      {[](SngParams& p) { p.search_ahead_m = -2; },
       "params.search_ahead_m: -2 must be finite and >= 0"},
      {[](SngParams& p) { p.heading_weight_m_per_rad = std::numeric_limits<double>::infinity(); },
       "params.heading_weight_m_per_rad: inf must be finite and >= 0"},
      {[](SngParams& p) { p.noise.longitudinal_sigma_m = -1; },
       "params.noise.longitudinal_sigma_m: -1 must be finite and >= 0"},
      {[](SngParams& p) { p.noise.lateral_sigma_m = kNaN; },
       "params.noise.lateral_sigma_m: nan must be finite and >= 0"},
      {[](SngParams& p) { p.noise.heading_sigma_rad = -1; },
       "params.noise.heading_sigma_rad: -1 must be finite and >= 0"},
      {[](SngParams& p) { p.noise.jitter_sigma_m = kNaN; },
       "params.noise.jitter_sigma_m: nan must be finite and >= 0"},
      {[](SngParams& p) { p.noise.clip_sigmas = 0; },
       "params.noise.clip_sigmas: 0 must be finite and > 0"},
  };
  SngParams().Validate();  // the defaults are valid
  for (const Case& c : cases) {
    SngParams params;
    c.set(params);
    try {
      params.Validate();
      ADD_FAILURE() << c.message << ": no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), c.message);
    }
  }
}

}  // namespace
}  // namespace sng
