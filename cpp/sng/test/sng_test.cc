#include "sng/sng.h"

#include <cmath>
#include <limits>
#include <stdexcept>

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
  EXPECT_EQ(sng.text, "In 35 m (4 s), turn left. Then turn right. Hint: enter the left turn lane.");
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

}  // namespace
}  // namespace sng
