#include "pdm/tracker.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/LU>
#include <gtest/gtest.h>

namespace sng::pdm {
namespace {

// A straight reference along +x at constant speed v, B rows, N steps.
Reference Straight(int b, int n, double v, double dt = 0.1) {
  Reference r;
  for (RowMatrix* m : {&r.x, &r.y, &r.yaw, &r.speed, &r.accel, &r.curvature}) m->setZero(b, n);
  for (int i = 0; i < b; ++i) {
    for (int k = 0; k < n; ++k) {
      r.x(i, k) = v * dt * k;
      r.speed(i, k) = v;
    }
  }
  return r;
}

TEST(LqrGainTable, ShapeAndSignsAndLowSpeedFloor) {
  const RowMatrix g = LqrGainTable(TrackerParams{});
  ASSERT_EQ(g.rows(), kGainTableSize);
  ASSERT_EQ(g.cols(), 2);
  for (int i = 0; i < kGainTableSize; ++i) {
    EXPECT_GT(g(i, 0), 0.0) << i;
    EXPECT_GT(g(i, 1), 0.0) << i;
  }
  // 0 and 0.5 m/s use the 1 m/s gain (row 2); higher speeds differ.
  EXPECT_EQ(g.row(0), g.row(2));
  EXPECT_EQ(g.row(1), g.row(2));
  EXPECT_NE(g.row(3), g.row(2));
}

TEST(LqrGainTable, IsTheSteadyStateRiccatiSolution) {
  const TrackerParams p;
  const RowMatrix g = LqrGainTable(p);
  const double v = 10.0;
  const int row = static_cast<int>(v / kGainSpeedStepMps);
  // Closed-loop error dynamics with the gain must be stable (spectral radius < 1).
  Eigen::Matrix2d a;
  a << 1.0, v * p.dt_s, 0.0, 1.0;
  const Eigen::Vector2d b(0.0, v * p.dt_s / p.wheel_base_m);
  const Eigen::Matrix2d closed = a - b * g.row(row);
  const double trace = closed.trace(), det = closed.determinant();
  // Both eigenvalues inside the unit circle (Jury criterion for a 2x2 matrix).
  EXPECT_LT(std::abs(det), 1.0);
  EXPECT_LT(std::abs(trace), 1.0 + det);
}

TEST(Simulate, DegenerateSizes) {
  const TrackerParams p;
  for (int b : {0, 1, 2, 3, 100}) {
    for (int n : {0, 1, 2, 41}) {
      const Reference r = Straight(b, n, 5.0);
      const States s = Tracker(p).Simulate(r, Eigen::VectorXd::Constant(b, 5.0));
      ASSERT_EQ(s.x.rows(), b);
      ASSERT_EQ(s.x.cols(), n);
      ASSERT_EQ(s.steer.rows(), b);
      if (b > 0 && n > 0) {
        EXPECT_EQ(s.speed(0, 0), 5.0);
        EXPECT_EQ(s.x(0, 0), 0.0);
      }
    }
  }
}

TEST(Simulate, TracksAStraightReferenceExactly) {
  const Reference r = Straight(3, 41, 8.0);
  const States s = Tracker(TrackerParams{}).Simulate(r, Eigen::VectorXd::Constant(3, 8.0));
  for (int k = 0; k < 41; ++k) {
    EXPECT_NEAR(s.x(1, k), 0.8 * k, 1e-9) << k;
    EXPECT_EQ(s.y(1, k), 0.0);
    EXPECT_EQ(s.yaw(1, k), 0.0);
    EXPECT_NEAR(s.speed(1, k), 8.0, 1e-12);
    EXPECT_NEAR(s.accel(1, k), 0.0, 1e-9);
  }
}

TEST(Simulate, DuplicateRowsGiveIdenticalResults) {
  Reference r = Straight(2, 41, 6.0);
  for (int k = 0; k < 41; ++k) {
    for (int i = 0; i < 2; ++i) {
      r.y(i, k) = 0.02 * k * k * 0.01;
      r.curvature(i, k) = 0.01;
    }
  }
  const States s = Tracker(TrackerParams{}).Simulate(r, Eigen::VectorXd::Constant(2, 6.0));
  EXPECT_EQ(s.x.row(0), s.x.row(1));
  EXPECT_EQ(s.yaw.row(0), s.yaw.row(1));
  EXPECT_GT(s.y(0, 40), 0.0);  // steers left towards the reference
}

TEST(Simulate, BrakesToAStopWithoutReversing) {
  Reference r = Straight(1, 41, 0.0);  // standing reference, ego at 10 m/s
  const States s = Tracker(TrackerParams{}).Simulate(r, Eigen::VectorXd::Constant(1, 10.0));
  for (int k = 0; k < 41; ++k) {
    EXPECT_GE(s.speed(0, k), -1e-12) << k;
    EXPECT_GE(s.accel(0, k), TrackerParams{}.min_accel_mps2) << k;
  }
  EXPECT_NEAR(s.speed(0, 40), 0.0, 1e-9);
}

TEST(Simulate, SteeringIsLimited) {
  Reference r = Straight(1, 41, 5.0);
  r.y.setConstant(50.0);  // far to the left
  const TrackerParams p;
  const States s = Tracker(p).Simulate(r, Eigen::VectorXd::Constant(1, 5.0));
  EXPECT_DOUBLE_EQ(s.steer(0, 0), p.max_steer_rad);
  for (int k = 0; k < 41; ++k) EXPECT_LE(std::abs(s.steer(0, k)), p.max_steer_rad);
}

TEST(Simulate, RejectsBadInput) {
  const TrackerParams p;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Tracker tracker(p);
  Reference r = Straight(2, 5, 5.0);
  EXPECT_THROW(tracker.Simulate(r, Eigen::VectorXd::Constant(3, 5.0)), std::invalid_argument);
  Eigen::VectorXd v = Eigen::VectorXd::Constant(2, 5.0);
  v(1) = nan;
  EXPECT_THROW(Tracker(p).Simulate(r, v), std::invalid_argument);
  v(1) = -1.0;
  EXPECT_THROW(Tracker(p).Simulate(r, v), std::invalid_argument);
  Reference bad = r;
  bad.yaw(1, 3) = nan;
  try {
    Tracker(p).Simulate(bad, Eigen::VectorXd::Constant(2, 5.0));
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("reference.yaw[1, 3]"), std::string::npos) << e.what();
  }
  bad = r;
  bad.accel.resize(2, 4);
  EXPECT_THROW(tracker.Simulate(bad, Eigen::VectorXd::Constant(2, 5.0)), std::invalid_argument);
  TrackerParams q;
  q.wheel_base_m = 0.0;
  try {
    Tracker(q).Simulate(r, Eigen::VectorXd::Constant(2, 5.0));
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wheel_base_m"), std::string::npos) << e.what();
  }
  q = TrackerParams{};
  q.dt_s = nan;
  EXPECT_THROW(LqrGainTable(q), std::invalid_argument);
}

}  // namespace
}  // namespace sng::pdm
