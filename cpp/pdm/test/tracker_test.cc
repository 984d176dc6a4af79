#include "pdm/tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/LU>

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

Eigen::VectorXd Zeros(Eigen::Index b) { return Eigen::VectorXd::Zero(b); }

// Simulate from zero initial acceleration and steering.
States SimulateFromRest(const Tracker& tracker, const Reference& r, const Eigen::VectorXd& speed) {
  return tracker.Simulate(r, speed, Zeros(speed.size()), Zeros(speed.size()));
}

TrackerParams NoLag() {
  TrackerParams p;
  p.accel_time_constant_s = 0.0;
  p.steering_time_constant_s = 0.0;
  p.feedforward_preview_steps = 0;
  return p;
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
      const States s = SimulateFromRest(Tracker(p), r, Eigen::VectorXd::Constant(b, 5.0));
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
  const States s = SimulateFromRest(Tracker(TrackerParams{}), r, Eigen::VectorXd::Constant(3, 8.0));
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
  const States s = SimulateFromRest(Tracker(TrackerParams{}), r, Eigen::VectorXd::Constant(2, 6.0));
  EXPECT_EQ(s.x.row(0), s.x.row(1));
  EXPECT_EQ(s.yaw.row(0), s.yaw.row(1));
  EXPECT_GT(s.y(0, 40), 0.0);  // steers left towards the reference
}

TEST(Simulate, BrakesToAStopWithoutReversing) {
  Reference r = Straight(1, 41, 0.0);  // standing reference, ego at 10 m/s
  const States s =
      SimulateFromRest(Tracker(TrackerParams{}), r, Eigen::VectorXd::Constant(1, 10.0));
  for (int k = 0; k < 41; ++k) {
    EXPECT_GE(s.speed(0, k), -1e-12) << k;
    EXPECT_GE(s.accel(0, k), TrackerParams{}.min_accel_mps2) << k;
  }
  EXPECT_NEAR(s.speed(0, 40), 0.0, 1e-9);
}

TEST(Simulate, SteeringIsLimited) {
  Reference r = Straight(1, 41, 5.0);
  r.y.setConstant(50.0);  // far to the left
  for (const TrackerParams& p : {NoLag(), TrackerParams{}}) {
    const States s = SimulateFromRest(Tracker(p), r, Eigen::VectorXd::Constant(1, 5.0));
    // The command saturates at once; with the lag the applied angle gets there within 2 steps.
    const double gain = p.dt_s / (p.dt_s + p.steering_time_constant_s);
    EXPECT_DOUBLE_EQ(s.steer(0, 0), gain * p.max_steer_rad);
    EXPECT_NEAR(s.steer(0, 10), p.max_steer_rad, 1e-4);
    for (int k = 0; k < 41; ++k) EXPECT_LE(std::abs(s.steer(0, k)), p.max_steer_rad);
  }
  // An initial angle beyond the limit is applied clipped.
  const TrackerParams p;
  const States s = Tracker(p).Simulate(r, Eigen::VectorXd::Constant(1, 5.0), Zeros(1),
                                       Eigen::VectorXd::Constant(1, 3.0));
  EXPECT_DOUBLE_EQ(s.steer(0, 0), p.max_steer_rad);
}

// A constant command from an initial state: with the lateral and speed feedback off (Q = 0,
// lon_gain_per_s = 0) the commands are the reference's acceleration and the curvature's
// feed-forward angle, so the applied values are u_k = c + (u0 - c) (tau / (dt + tau))^(k + 1).
TEST(Simulate, FirstOrderStepResponseMatchesTheFormula) {
  TrackerParams p;
  p.lat_q_offset = 0.0;
  p.lat_q_heading = 0.0;
  p.lon_gain_per_s = 0.0;
  const int n = 41;
  Reference r = Straight(2, n, 5.0);
  r.accel.setConstant(1.0);
  r.curvature.setConstant(0.02);
  const Eigen::VectorXd speed = Eigen::VectorXd::Constant(2, 5.0);
  Eigen::VectorXd accel0(2), steer0(2);
  accel0 << -0.5, 0.0;
  steer0 << 0.05, 0.0;
  const States s = Tracker(p).Simulate(r, speed, accel0, steer0);
  const double accel_cmd = 1.0, steer_cmd = std::atan(p.wheel_base_m * 0.02);
  const double accel_keep = p.accel_time_constant_s / (p.dt_s + p.accel_time_constant_s);
  const double steer_keep = p.steering_time_constant_s / (p.dt_s + p.steering_time_constant_s);
  EXPECT_NEAR(accel_keep, 2.0 / 3.0, 1e-15);  // 0.2 / (0.1 + 0.2)
  EXPECT_NEAR(steer_keep, 1.0 / 3.0, 1e-15);  // 0.05 / (0.1 + 0.05)
  for (int b = 0; b < 2; ++b) {
    double v = 5.0, yaw = 0.0;
    for (int k = 0; k + 1 < n; ++k) {
      const double a = accel_cmd + (accel0(b) - accel_cmd) * std::pow(accel_keep, k + 1);
      const double d = steer_cmd + (steer0(b) - steer_cmd) * std::pow(steer_keep, k + 1);
      EXPECT_NEAR(s.accel(b, k), a, 1e-12) << b << " " << k;
      EXPECT_NEAR(s.steer(b, k), d, 1e-12) << b << " " << k;
      EXPECT_NEAR(s.speed(b, k), v, 1e-9) << b << " " << k;
      EXPECT_NEAR(s.yaw(b, k), yaw, 1e-9) << b << " " << k;
      yaw += v / p.wheel_base_m * std::tan(d) * p.dt_s;  // the applied angle drives the step
      v += a * p.dt_s;
    }
  }
  // Half the step is reached after ln 2 / ln(1 / keep) steps: 1.7 for 0.2 s, 0.63 for 0.05 s.
  EXPECT_LT(s.accel(1, 0), 0.5);
  EXPECT_GT(s.accel(1, 1), 0.5);
  EXPECT_GT(s.steer(1, 0), 0.5 * steer_cmd);
}

TEST(Simulate, ZeroTimeConstantsApplyTheCommandsAtOnce) {
  // tau = 0 is the former tracker: the initial actuator state has no effect, and every output
  // equals the instant tracker's whatever the initial state.
  TrackerParams p = NoLag();
  p.lon_gain_per_s = 0.0;
  Reference r = Straight(3, 41, 0.0);
  for (int k = 0; k < 41; ++k) {
    for (int b = 0; b < 3; ++b) {
      r.x(b, k) = 0.5 * 0.01 * k * k * 1.0;  // 1 m/s^2 from rest
      r.speed(b, k) = 0.1 * k;
      r.accel(b, k) = 1.0;
      r.curvature(b, k) = 0.01 * b;
    }
  }
  Eigen::VectorXd accel0(3), steer0(3);
  accel0 << -3.0, 2.0, 0.0;
  steer0 << 0.3, -0.2, 0.0;
  const Eigen::VectorXd speed = Zeros(3);
  const States lagless = Tracker(p).Simulate(r, speed, accel0, steer0);
  const States from_zero = SimulateFromRest(Tracker(p), r, speed);
  EXPECT_DOUBLE_EQ(lagless.accel(0, 0), 1.0);  // no ramp from -3
  for (RowMatrix States::*m :
       {&States::x, &States::y, &States::yaw, &States::speed, &States::accel, &States::steer}) {
    EXPECT_EQ(lagless.*m, from_zero.*m);
  }
  // With the default lag the same start ramps from the initial acceleration.
  const States lagged = Tracker(TrackerParams{}).Simulate(r, speed, accel0, steer0);
  EXPECT_LT(lagged.accel(1, 0), 2.0);
  EXPECT_GT(lagged.accel(1, 0), 1.0);
}

TEST(Simulate, LaggedBrakingStillStopsWithoutReversing) {
  Reference r = Straight(3, 41, 0.0);  // standing reference
  const Eigen::VectorXd speed = (Eigen::VectorXd(3) << 1.0, 0.0, 3.0).finished();
  const Eigen::VectorXd accel0 = (Eigen::VectorXd(3) << -9.0, -4.0, 0.0).finished();
  const TrackerParams p;
  const States s = Tracker(p).Simulate(r, speed, accel0, Zeros(3));
  for (int b = 0; b < 3; ++b) {
    for (int k = 0; k < 41; ++k) {
      EXPECT_GE(s.speed(b, k), -1e-12) << b << " " << k;
      EXPECT_GE(s.accel(b, k), p.min_accel_mps2) << b << " " << k;
    }
    EXPECT_NEAR(s.speed(b, 40), 0.0, 1e-9) << b;
  }
  // 1 m/s, braking at 9 m/s^2, command -2 (speed error x 2/s): applied 2/3 (-9) + 1/3 (-2);
  // the next step's filtered value (-4.7) would reverse, so the car stops there at 0.
  EXPECT_NEAR(s.accel(0, 0), 2.0 / 3.0 * -9.0 + 1.0 / 3.0 * -2.0, 1e-12);
  EXPECT_NEAR(s.speed(0, 2), 0.0, 1e-12);
  EXPECT_EQ(s.accel(1, 0), 0.0);  // standing: the lagged braking cannot move it backwards
}

TEST(Simulate, RejectsBadInput) {
  const TrackerParams p;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Tracker tracker(p);
  Reference r = Straight(2, 5, 5.0);
  EXPECT_THROW(SimulateFromRest(tracker, r, Eigen::VectorXd::Constant(3, 5.0)),
               std::invalid_argument);
  Eigen::VectorXd v = Eigen::VectorXd::Constant(2, 5.0);
  v(1) = nan;
  EXPECT_THROW(SimulateFromRest(Tracker(p), r, v), std::invalid_argument);
  v(1) = -1.0;
  EXPECT_THROW(SimulateFromRest(Tracker(p), r, v), std::invalid_argument);
  Reference bad = r;
  bad.yaw(1, 3) = nan;
  try {
    SimulateFromRest(Tracker(p), bad, Eigen::VectorXd::Constant(2, 5.0));
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("reference.yaw[1, 3]"), std::string::npos) << e.what();
  }
  bad = r;
  bad.accel.resize(2, 4);
  EXPECT_THROW(SimulateFromRest(tracker, bad, Eigen::VectorXd::Constant(2, 5.0)),
               std::invalid_argument);
  TrackerParams q;
  q.wheel_base_m = 0.0;
  try {
    SimulateFromRest(Tracker(q), r, Eigen::VectorXd::Constant(2, 5.0));
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wheel_base_m"), std::string::npos) << e.what();
  }
  q = TrackerParams{};
  q.dt_s = nan;
  EXPECT_THROW(LqrGainTable(q), std::invalid_argument);
  // Initial actuator state: one entry per plan, finite.
  const Eigen::VectorXd v2 = Eigen::VectorXd::Constant(2, 5.0);
  EXPECT_THROW(tracker.Simulate(r, v2, Zeros(3), Zeros(2)), std::invalid_argument);
  EXPECT_THROW(tracker.Simulate(r, v2, Zeros(2), Zeros(0)), std::invalid_argument);
  for (const auto& [accel, steer, field] :
       {std::tuple{0.0, nan, "steer_rad[1]"},
        std::tuple{std::numeric_limits<double>::infinity(), 0.0, "accel_mps2[1]"}}) {
    Eigen::VectorXd a = Zeros(2), d = Zeros(2);
    a(1) = accel;
    d(1) = steer;
    try {
      tracker.Simulate(r, v2, a, d);
      FAIL() << "no throw for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

TEST(Simulate, FeedForwardIsTakenPreviewStepsAhead) {
  // No lag and no feedback: the applied acceleration and steering are the reference's
  // feed-forward, taken feedforward_preview_steps ahead (the last step's beyond the horizon).
  const int n = 21;
  Reference r = Straight(1, n, 5.0);
  for (int k = 10; k < n; ++k) {
    r.accel(0, k) = -2.0;
    r.curvature(0, k) = 0.05;
  }
  for (int preview : {0, 1, 2, 5, 30}) {
    TrackerParams p = NoLag();
    p.lon_gain_per_s = 0.0;  // also zeroes the position loop
    p.lat_q_offset = 0.0;
    p.lat_q_heading = 0.0;
    p.feedforward_preview_steps = preview;
    const Tracker tracker(p);
    // Zero LQR weights give zero lateral gains: steering = feed-forward only.
    ASSERT_NEAR(tracker.gains().cwiseAbs().maxCoeff(), 0.0, 1e-12);
    const States s = SimulateFromRest(tracker, r, Eigen::VectorXd::Constant(1, 5.0));
    for (int k = 0; k + 1 < n; ++k) {
      const int kf = std::min(k + preview, n - 1);
      EXPECT_DOUBLE_EQ(s.accel(0, k), r.accel(0, kf)) << preview << " " << k;
      EXPECT_NEAR(s.steer(0, k), std::atan(p.wheel_base_m * r.curvature(0, kf)), 1e-15)
          << preview << " " << k;
    }
  }
}

TEST(TrackerParams, FeedForwardPreviewIsValidated) {
  for (int preview : {-1, 101, -100}) {
    TrackerParams p;
    p.feedforward_preview_steps = preview;
    try {
      const Tracker tracker{p};
      FAIL() << "no throw for preview " << preview << ", gains " << tracker.gains().rows();
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("TrackerParams.feedforward_preview_steps"),
                std::string::npos)
          << e.what();
    }
  }
  for (int preview : {0, 2, 100}) {
    TrackerParams p;
    p.feedforward_preview_steps = preview;
    EXPECT_NO_THROW(Tracker{p}) << preview;
  }
}

TEST(TrackerParams, TimeConstantsAreValidated) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    double accel_tau, steer_tau;
    const char* field;  // nullptr: valid
  };
  const std::vector<Case> cases = {
      {0.2, 0.05, nullptr},
      {0.0, 0.0, nullptr},
      {5.0, 1e-9, nullptr},
      {-0.1, 0.05, "accel_time_constant_s"},
      {nan, 0.05, "accel_time_constant_s"},
      {inf, 0.05, "accel_time_constant_s"},
      {0.2, -1e-3, "steering_time_constant_s"},
      {0.2, nan, "steering_time_constant_s"},
      {0.2, -inf, "steering_time_constant_s"},
  };
  for (const Case& c : cases) {
    TrackerParams p;
    p.accel_time_constant_s = c.accel_tau;
    p.steering_time_constant_s = c.steer_tau;
    if (c.field == nullptr) {
      EXPECT_NO_THROW(Tracker{p}) << c.accel_tau << " " << c.steer_tau;
      continue;
    }
    try {
      const Tracker tracker{p};
      FAIL() << "no throw for " << c.field << ", gains " << tracker.gains().rows();
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("TrackerParams.") + c.field),
                std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace sng::pdm
