#include "pdm/idm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

namespace sng::pdm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// One object standing (or moving at speed) on the centerline, its rear at rear_s.
IdmObjects OneObject(int n, double rear_s, double speed = 0.0, double length = 4.5) {
  IdmObjects o;
  o.rear_s = RowMatrix::Constant(1, n, rear_s);
  for (int t = 0; t < n; ++t) o.rear_s(0, t) += speed * 0.1 * t;
  o.front_s = o.rear_s.array() + length;
  o.speed = RowMatrix::Constant(1, n, speed);
  o.lateral_m = RowMatrix::Zero(1, n);
  o.half_width_m = RowMatrix::Constant(1, n, 2.0);
  return o;
}

TEST(IdmAccel, FreeRoadAndFollowing) {
  const IdmParams p;
  EXPECT_DOUBLE_EQ(IdmAccel(0.0, 10.0, kInf, 0.0, p), p.max_accel_mps2);
  EXPECT_DOUBLE_EQ(IdmAccel(10.0, 10.0, kInf, 0.0, p), 0.0);
  EXPECT_LT(IdmAccel(10.0, 10.0, 5.0, 5.0, p), -p.comfort_decel_mps2);
  // Desired speed floored at 0.1 m/s: a standing target never divides by zero.
  EXPECT_TRUE(std::isfinite(IdmAccel(1.0, 0.0, kInf, 0.0, p)));
}

TEST(IdmRollout, DegenerateSizes) {
  for (int props : {0, 1, 2, 3, 100}) {
    for (int steps : {0, 1, 40}) {
      const RowMatrix s =
          IdmRollout(5.0, Eigen::VectorXd::Constant(props, 10.0), Eigen::VectorXd::Zero(props),
                     IdmObjects{}, kInf, 3.7, 0.1, steps, IdmParams{});
      ASSERT_EQ(s.rows(), props);
      ASSERT_EQ(s.cols(), steps + 1);
      for (int p = 0; p < props; ++p) EXPECT_EQ(s(p, 0), 0.0);
    }
  }
}

TEST(IdmRollout, DuplicateProposalsAreIdentical) {
  const RowMatrix s = IdmRollout(8.0, Eigen::VectorXd::Constant(2, 12.0), Eigen::VectorXd::Zero(2),
                                 OneObject(41, 40.0, 3.0), kInf, 3.7, 0.1, 40, IdmParams{});
  EXPECT_EQ(s.row(0), s.row(1));
}

TEST(IdmRollout, StopsBehindAStandingObjectAndAtAStopLine) {
  const double front = 3.7;
  for (bool line : {false, true}) {
    const IdmObjects objects = line ? IdmObjects{} : OneObject(201, 30.0);
    const RowMatrix s =
        IdmRollout(10.0, Eigen::VectorXd::Constant(1, 14.0), Eigen::VectorXd::Zero(1), objects,
                   line ? 30.0 : kInf, front, 0.1, 200, IdmParams{});
    for (int t = 1; t <= 200; ++t) EXPECT_GE(s(0, t), s(0, t - 1)) << t;  // never reverses
    EXPECT_LT(s(0, 200) + front, 30.0) << line;                           // nose before it
    EXPECT_GT(s(0, 200) + front, 30.0 - 3.0) << line;                     // but close to it
  }
}

TEST(IdmRollout, IgnoresObjectsOutsideTheCorridorOrBehind) {
  IdmObjects side = OneObject(41, 20.0);
  side.lateral_m.setConstant(3.5);  // next lane
  IdmObjects behind = OneObject(41, -20.0);
  IdmObjects absent = OneObject(41, -kInf);
  absent.front_s.setConstant(-kInf);
  absent.lateral_m.setConstant(kInf);
  absent.half_width_m.setConstant(kNan);
  const RowMatrix free_road =
      IdmRollout(8.0, Eigen::VectorXd::Constant(1, 12.0), Eigen::VectorXd::Zero(1), IdmObjects{},
                 kInf, 3.7, 0.1, 40, IdmParams{});
  for (const IdmObjects& o : {side, behind, absent}) {
    const RowMatrix s = IdmRollout(8.0, Eigen::VectorXd::Constant(1, 12.0),
                                   Eigen::VectorXd::Zero(1), o, kInf, 3.7, 0.1, 40, IdmParams{});
    EXPECT_EQ(s, free_road);
  }
  // The same side object blocks the proposal offset towards it.
  const RowMatrix shifted =
      IdmRollout(8.0, Eigen::VectorXd::Constant(1, 12.0), Eigen::VectorXd::Constant(1, 3.5), side,
                 kInf, 3.7, 0.1, 40, IdmParams{});
  EXPECT_LT(shifted(0, 40), free_road(0, 40));
}

TEST(IdmRollout, MaxDecelLimitsTheBraking) {
  // A standing object 8 m ahead of the nose at 10 m/s: the IDM alone brakes far beyond 8 m/s^2.
  IdmParams limited;
  limited.max_decel_mps2 = 8.0;
  for (const IdmParams& p : {IdmParams{}, limited}) {
    const RowMatrix s =
        IdmRollout(10.0, Eigen::VectorXd::Constant(1, 14.0), Eigen::VectorXd::Zero(1),
                   OneObject(41, 11.7), kInf, 3.7, 0.1, 40, p);
    double min_accel = kInf;
    for (int t = 2; t <= 40; ++t) {
      min_accel = std::min(min_accel, (s(0, t) - 2 * s(0, t - 1) + s(0, t - 2)) / 0.01);
    }
    if (std::isinf(p.max_decel_mps2)) {
      EXPECT_LT(min_accel, -20.0);
    } else {
      EXPECT_GE(min_accel, -8.0 - 1e-9);
    }
  }
  IdmParams bad;
  bad.max_decel_mps2 = 0.0;
  EXPECT_THROW(ValidateIdmParams(bad), std::invalid_argument);
  bad.max_decel_mps2 = kNan;
  EXPECT_THROW(ValidateIdmParams(bad), std::invalid_argument);
}

TEST(IdmRollout, RejectsBadInput) {
  const IdmObjects o = OneObject(41, 20.0);
  const Eigen::VectorXd v0 = Eigen::VectorXd::Constant(2, 10.0);
  const Eigen::VectorXd off = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(IdmRollout(kNan, v0, off, o, kInf, 3.7, 0.1, 40, IdmParams{}),
               std::invalid_argument);
  EXPECT_THROW(IdmRollout(5.0, v0, Eigen::VectorXd::Zero(3), o, kInf, 3.7, 0.1, 40, IdmParams{}),
               std::invalid_argument);
  EXPECT_THROW(IdmRollout(5.0, v0, off, o, kInf, 3.7, 0.1, 39, IdmParams{}),  // 40 != 41 steps
               std::invalid_argument);
  EXPECT_THROW(IdmRollout(5.0, v0, off, o, kNan, 3.7, 0.1, 40, IdmParams{}), std::invalid_argument);
  EXPECT_THROW(IdmRollout(5.0, v0, off, o, kInf, 3.7, 0.0, 40, IdmParams{}), std::invalid_argument);
  IdmParams bad;
  bad.comfort_decel_mps2 = 0.0;
  try {
    IdmRollout(5.0, v0, off, o, kInf, 3.7, 0.1, 40, bad);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("comfort_decel_mps2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sng::pdm
