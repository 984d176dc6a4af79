#include "features/plan_smoothing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace sng {
namespace features {
namespace {

using Poses = std::vector<std::array<double, 3>>;

std::vector<double> Times(int n) {
  std::vector<double> t;
  for (int k = 1; k <= n; ++k) t.push_back(0.5 * k);
  return t;
}

// Poses on a circle of radius r left of the ego at speed v, plus a lateral offset per pose.
Poses Arc(double v, double r, const std::vector<double>& jitter) {
  Poses p;
  const std::vector<double> t = Times(static_cast<int>(jitter.size()));
  for (size_t k = 0; k < t.size(); ++k) {
    const double a = v * t[k] / r;
    p.push_back({(r - jitter[k]) * std::sin(a), r - (r - jitter[k]) * std::cos(a), a});
  }
  return p;
}

void ExpectThrowsNaming(const std::function<void()>& f, const std::string& what) {
  try {
    f();
    FAIL() << "no exception, expected one naming " << what;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(PlanSmoothingTest, KeepsAPlanThePolynomialHolds) {
  // constant speed 8 m/s straight ahead: x = 8 t is in the fit's family, so nothing moves
  Poses plan;
  for (double t : Times(8)) plan.push_back({8.0 * t, 0.0, 0.0});
  const PlanSmoothing s = SmoothPlan(plan, Times(8), 8.0, 0.0);
  ASSERT_TRUE(s.smoothed) << s.why_not;
  EXPECT_LT(s.max_deviation_m, 1e-9);
  for (size_t k = 0; k < plan.size(); ++k) {
    EXPECT_NEAR(s.poses[k][0], plan[k][0], 1e-9);
    EXPECT_NEAR(s.poses[k][1], 0.0, 1e-9);
    EXPECT_NEAR(s.poses[k][2], 0.0, 1e-9);
  }
}

TEST(PlanSmoothingTest, RemovesJitterAndTakesHeadingsFromTheFit) {
  const std::vector<double> jitter = {0.1, -0.1, 0.1, -0.1, 0.1, -0.1, 0.1, -0.1};
  const Poses clean = Arc(6.0, 30.0, std::vector<double>(8, 0.0));
  Poses noisy = Arc(6.0, 30.0, jitter);
  for (size_t k = 0; k < noisy.size(); ++k) noisy[k][2] += (k % 2 ? -0.05 : 0.05);  // yaw too
  const PlanSmoothing s = SmoothPlan(noisy, Times(8), 6.0, 0.0);
  ASSERT_TRUE(s.smoothed) << s.why_not;
  EXPECT_LE(s.max_deviation_m, 0.5);
  double raw_err = 0, fit_err = 0, raw_yaw = 0, fit_yaw = 0;  // sums of squares
  for (size_t k = 0; k < clean.size(); ++k) {
    raw_err += std::pow(noisy[k][0] - clean[k][0], 2) + std::pow(noisy[k][1] - clean[k][1], 2);
    fit_err += std::pow(s.poses[k][0] - clean[k][0], 2) + std::pow(s.poses[k][1] - clean[k][1], 2);
    raw_yaw += std::pow(noisy[k][2] - clean[k][2], 2);
    fit_yaw += std::pow(s.poses[k][2] - clean[k][2], 2);
  }
  EXPECT_LT(fit_err, 0.5 * raw_err);  // the jitter is more than halved
  EXPECT_LT(fit_yaw, 0.5 * raw_yaw);  // the heading follows the arc, not the model's wiggle
}

TEST(PlanSmoothingTest, KeepsTheModelsPlanWhenTheFitMovesAPoseTooFar) {
  Poses plan;
  for (double t : Times(8)) plan.push_back({8.0 * t, 0.0, 0.0});
  plan[3][1] = 2.0;  // a kink no degree-4 polynomial follows within 0.5 m
  const PlanSmoothing s = SmoothPlan(plan, Times(8), 8.0, 0.0);
  EXPECT_FALSE(s.smoothed);
  EXPECT_GT(s.max_deviation_m, 0.5);
  EXPECT_NE(s.why_not.find("max_deviation_m"), std::string::npos) << s.why_not;
  for (size_t k = 0; k < plan.size(); ++k) EXPECT_EQ(s.poses[k], plan[k]);
}

TEST(PlanSmoothingTest, AShortPlanIsMovedByAShareOfItsLengthAtMost) {
  // creeping 1.5 m in 4 s with 0.1 m of jitter: the fit would move poses by more than 5 % of
  // the plan's length (7.5 cm), so the model's plan is kept (near a car ahead, the fit must
  // not carry the ego further than the model meant)
  Poses plan;
  int k = 0;
  for (double t : Times(8)) plan.push_back({0.375 * t, (k++ % 2 ? -0.1 : 0.1), 0.0});
  const PlanSmoothing s = SmoothPlan(plan, Times(8), 0.375, 0.0);
  EXPECT_FALSE(s.smoothed);
  EXPECT_NE(s.why_not.find("max_relative_deviation 0.05"), std::string::npos) << s.why_not;
  PlanSmoothingParams p;
  p.max_relative_deviation = 1.0;  // the absolute bound alone: smoothed
  EXPECT_TRUE(SmoothPlan(plan, Times(8), 0.375, 0.0, p).smoothed);
}

TEST(PlanSmoothingTest, NeverStepsBackwardsThroughAStop) {
  // braking from 8 m/s at 4 m/s^2 to a stop at 2 s, then standing: a polynomial through it
  // overshoots the stop and comes back, which is not driven
  Poses plan;
  for (double t : Times(8)) {
    const double tt = std::min(t, 2.0);
    plan.push_back({8.0 * tt - 2.0 * tt * tt, 0.0, 0.0});
  }
  PlanSmoothingParams p;
  p.max_deviation_m = 10.0;  // only the direction rule decides
  const PlanSmoothing s = SmoothPlan(plan, Times(8), 8.0, 0.0, p);
  EXPECT_FALSE(s.smoothed);
  EXPECT_NE(s.why_not.find("against the plan's direction"), std::string::npos) << s.why_not;
}

TEST(PlanSmoothingTest, StandingEgoKeepsTheModelsHeading) {
  Poses plan(8, {0.0, 0.0, 0.2});
  const PlanSmoothing s = SmoothPlan(plan, Times(8), 0.0, 0.0);
  ASSERT_TRUE(s.smoothed) << s.why_not;
  for (const auto& q : s.poses) {
    EXPECT_NEAR(q[0], 0.0, 1e-12);
    EXPECT_NEAR(q[1], 0.0, 1e-12);
    EXPECT_EQ(q[2], 0.2);  // below min_heading_speed_mps
  }
}

TEST(PlanSmoothingTest, TooFewPosesAreKept) {
  Poses plan = {{1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}};
  const PlanSmoothing s = SmoothPlan(plan, Times(4), 2.0, 0.0);
  EXPECT_FALSE(s.smoothed);
  EXPECT_NE(s.why_not.find("at least 5"), std::string::npos) << s.why_not;
  EXPECT_EQ(s.poses, plan);
}

TEST(PlanSmoothingTest, BadInputNamesTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Poses plan;
  for (double t : Times(8)) plan.push_back({t, 0.0, 0.0});
  ExpectThrowsNaming([&] { SmoothPlan(plan, Times(7), 1, 0); }, "8 poses but 7 times");
  ExpectThrowsNaming([&] { SmoothPlan(plan, Times(8), nan, 0); }, "ego velocity");
  Poses bad = plan;
  bad[2][1] = nan;
  ExpectThrowsNaming([&] { SmoothPlan(bad, Times(8), 1, 0); }, "pose 2 value 1");
  std::vector<double> t = Times(8);
  t[4] = t[3];
  ExpectThrowsNaming([&] { SmoothPlan(plan, t, 1, 0); }, "times[4]");
  PlanSmoothingParams p;
  p.degree = 9;
  ExpectThrowsNaming([&] { SmoothPlan(plan, Times(8), 1, 0, p); }, "degree 9");
  p = {};
  p.max_deviation_m = 0;
  ExpectThrowsNaming([&] { SmoothPlan(plan, Times(8), 1, 0, p); }, "max_deviation_m 0");
  p = {};
  p.max_relative_deviation = 0;
  ExpectThrowsNaming([&] { SmoothPlan(plan, Times(8), 1, 0, p); }, "max_relative_deviation 0");
  p = {};
  p.min_heading_speed_mps = -1;
  ExpectThrowsNaming([&] { SmoothPlan(plan, Times(8), 1, 0, p); }, "min_heading_speed_mps -1");
}

}  // namespace
}  // namespace features
}  // namespace sng
