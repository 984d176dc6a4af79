#include "sng/localization.h"

#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "test_util.h"

namespace sng {
namespace {

using V = Eigen::Vector2d;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(LocalizationTest, StraightRouteTable) {
  const Route route(test::StraightPoints(100, 10), {});
  const SngParams params;
  struct Case {
    const char* name;
    Pose2 ego;
    double s, lateral, heading;
    bool off_route;
  };
  const std::vector<Case> cases = {
      {"on the line", {42, 0, 0}, 42, 0, 0, false},
      {"left of it", {42, 1.5, 0.1}, 42, 1.5, 0.1, false},
      {"right of it", {42, -2, -0.2}, 42, -2, -0.2, false},
      {"far right", {42, -6, 0}, 42, -6, 0, true},
      {"behind the start", {-3, 0, 0}, 0, 3, 0, false},
      {"far behind the start", {-30, 0, 0}, 0, 30, 0, true},
      {"past the end", {104, 3, 0}, 100, 5, 0, false},
      {"well past the end", {110, 0, 0}, 100, 10, 0, true},
      {"at a vertex", {30, 1, 0}, 30, 1, 0, false},
      {"heading wraps", {10, 0, 3 * M_PI / 2}, 10, 0, -M_PI / 2, false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    for (const std::optional<double> hint : {std::optional<double>(), std::optional<double>(c.s)}) {
      const Localization loc = Localize(route, c.ego, hint, params);
      EXPECT_NEAR(loc.s, c.s, 1e-12);
      EXPECT_NEAR(loc.lateral_offset, c.lateral, 1e-12);
      EXPECT_NEAR(loc.heading_error, c.heading, 1e-12);
      EXPECT_EQ(loc.off_route, c.off_route);
    }
  }
}

TEST(LocalizationTest, RejectsNonFiniteInput) {
  const Route route(test::StraightPoints(10), {});
  const SngParams params;
  struct Case {
    Pose2 ego;
    std::optional<double> hint;
    const char* message;
  };
  for (const Case& c : std::vector<Case>{{{kNaN, 0, 0}, {}, "ego.x: nan is not finite"},
                                         {{0, kInf, 0}, {}, "ego.y: inf is not finite"},
                                         {{0, 0, kNaN}, {}, "ego.yaw: nan is not finite"},
                                         {{0, 0, 0}, kNaN, "s_hint: nan is not finite"},
                                         {{0, 0, 0}, -kInf, "s_hint: -inf is not finite"}}) {
    try {
      Localize(route, c.ego, c.hint, params);
      ADD_FAILURE() << c.message << ": no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), c.message);
    }
  }
  SngParams bad;
  bad.off_route_threshold_m = -1;
  EXPECT_THROW(Localize(route, {0, 0, 0}, {}, bad), std::invalid_argument);
}

TEST(LocalizationTest, UTurnLegsAreSeparatedByHeading) {
  // Legs 4 m apart; ego 2.2 m left of the outbound leg (1.8 m from the return leg).
  const Route route(test::UTurnPoints(50, 2.0), {});
  const SngParams params;
  const Localization out = Localize(route, {20, 2.2, 0.0}, {}, params);
  EXPECT_NEAR(out.s, 20, 1e-9);
  EXPECT_NEAR(out.lateral_offset, 2.2, 1e-9);
  // Same place heading -x: the return leg (1.8 m to its right).
  const Localization back = Localize(route, {20, 2.2, M_PI}, {}, params);
  EXPECT_GT(back.s, 50);
  EXPECT_NEAR(back.lateral_offset, 1.8, 1e-9);  // heading -x, so -y is its left
}

TEST(LocalizationTest, HintKeepsProgressOnHairpinWhereGlobalJumps) {
  // Hairpin legs 6 m apart. An ego drifting 3.2 m left while heading along the outbound leg
  // but yawed towards the return leg: the global best is the return leg; the hint keeps it out.
  const Route route(test::UTurnPoints(60, 3.0), {});
  SngParams params;
  params.heading_weight_m_per_rad = 0.0;  // distance only: the hardest case for the hint
  const Pose2 ego{30, 3.2, 0.0};
  const Localization global = Localize(route, ego, {}, params);
  EXPECT_GT(global.s, 60);  // jumped to the return leg
  const Localization hinted = Localize(route, ego, 29.0, params);
  EXPECT_NEAR(hinted.s, 30, 1e-9);
  EXPECT_NEAR(hinted.lateral_offset, 3.2, 1e-9);
}

TEST(LocalizationTest, HintFollowsLoopLapsWithoutJumping) {
  // Three laps over the same circle: every lap passes the same points.
  const double radius = 20;
  const Route route(test::LoopPoints(radius, 3), {});
  const double lap = route.length() / 3;
  SngParams params;
  std::optional<double> s = 0.0;
  double previous = 0;
  for (int k = 0; k <= 300; ++k) {
    const double a = -M_PI / 2 + 2 * M_PI * 3 * k / 300.0;
    const Pose2 ego{radius * std::cos(a), radius + radius * std::sin(a), a + M_PI / 2};
    const Localization loc = Localize(route, ego, s, params);
    if (k > 0) {
      EXPECT_GT(loc.s, previous) << "k=" << k;
      EXPECT_LT(loc.s - previous, 2.0) << "k=" << k;
    }
    previous = loc.s;
    s = loc.s;
  }
  EXPECT_NEAR(previous, 3 * lap, 1e-6);
  // Without a hint, the same pose is on the first lap.
  EXPECT_LT(Localize(route, {0, 2 * radius, M_PI}, {}, params).s, lap);
}

TEST(LocalizationTest, OffRouteHintFallsBackToGlobalSearch) {
  const Route route(test::StraightPoints(200), {});
  const SngParams params;
  const Localization loc = Localize(route, {150, 0.5, 0}, 10.0, params);  // stale hint
  EXPECT_NEAR(loc.s, 150, 1e-12);
  EXPECT_FALSE(loc.off_route);
}

}  // namespace
}  // namespace sng
