#include "pdm/tracker.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Dense>

#include "pdm/float_mod.h"

namespace sng::pdm {
namespace {

void Require(bool ok, const char* field, double value, const char* rule) {
  if (ok) return;
  std::ostringstream s;
  s << "TrackerParams." << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

void CheckShape(const RowMatrix& m, const char* name, Eigen::Index rows, Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols) {
    std::ostringstream s;
    s << "reference." << name << " must have shape (" << rows << ", " << cols << ") like "
      << "reference.x, got (" << m.rows() << ", " << m.cols() << ")";
    throw std::invalid_argument(s.str());
  }
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      if (!std::isfinite(m(i, j))) {
        std::ostringstream s;
        s << "reference." << name << "[" << i << ", " << j << "] must be finite, got " << m(i, j);
        throw std::invalid_argument(s.str());
      }
    }
  }
}

}  // namespace

void ValidateTrackerParams(const TrackerParams& p) {
  Require(std::isfinite(p.dt_s) && p.dt_s > 0.0, "dt_s", p.dt_s, "finite and > 0");
  Require(std::isfinite(p.lat_q_offset) && p.lat_q_offset >= 0.0, "lat_q_offset", p.lat_q_offset,
          "finite and >= 0");
  Require(std::isfinite(p.lat_q_heading) && p.lat_q_heading >= 0.0, "lat_q_heading",
          p.lat_q_heading, "finite and >= 0");
  Require(std::isfinite(p.lat_r_steer) && p.lat_r_steer > 0.0, "lat_r_steer", p.lat_r_steer,
          "finite and > 0");
  Require(std::isfinite(p.lon_gain_per_s), "lon_gain_per_s", p.lon_gain_per_s, "finite");
  Require(std::isfinite(p.max_steer_rad) && p.max_steer_rad > 0.0, "max_steer_rad", p.max_steer_rad,
          "finite and > 0");
  Require(std::isfinite(p.max_accel_mps2), "max_accel_mps2", p.max_accel_mps2, "finite");
  Require(std::isfinite(p.min_accel_mps2) && p.min_accel_mps2 <= p.max_accel_mps2, "min_accel_mps2",
          p.min_accel_mps2, "finite and <= max_accel_mps2");
  Require(std::isfinite(p.wheel_base_m) && p.wheel_base_m > 0.0, "wheel_base_m", p.wheel_base_m,
          "finite and > 0");
  Require(std::isfinite(p.accel_time_constant_s) && p.accel_time_constant_s >= 0.0,
          "accel_time_constant_s", p.accel_time_constant_s, "finite and >= 0");
  Require(std::isfinite(p.steering_time_constant_s) && p.steering_time_constant_s >= 0.0,
          "steering_time_constant_s", p.steering_time_constant_s, "finite and >= 0");
  Require(p.feedforward_preview_steps >= 0 && p.feedforward_preview_steps <= 100,
          "feedforward_preview_steps", p.feedforward_preview_steps, "in [0, 100]");
}

RowMatrix LqrGainTable(const TrackerParams& params) {
  ValidateTrackerParams(params);
  const double dt = params.dt_s;
  Eigen::Matrix2d q = Eigen::Matrix2d::Zero();
  q(0, 0) = params.lat_q_offset;
  q(1, 1) = params.lat_q_heading;
  const double r = params.lat_r_steer;
  RowMatrix gains = RowMatrix::Zero(kGainTableSize, 2);
  for (int i = 0; i < kGainTableSize; ++i) {
    const double v = std::max(kGainSpeedStepMps * i, 1.0);
    Eigen::Matrix2d a;
    a << 1.0, v * dt, 0.0, 1.0;
    Eigen::Vector2d b(0.0, v * dt / params.wheel_base_m);
    Eigen::Matrix2d p = q;
    auto gain = [&](const Eigen::Matrix2d& pm) -> Eigen::RowVector2d {
      const double denom = r + b.dot(pm * b);
      return (b.transpose() * pm * a) / denom;
    };
    for (int it = 0; it < 500; ++it) {  // Riccati iteration to the steady state
      const Eigen::RowVector2d k = gain(p);
      const Eigen::Matrix2d p_next = q + a.transpose() * p * (a - b * k);
      const bool converged = (p_next - p).cwiseAbs().maxCoeff() < 1e-10;
      p = p_next;
      if (converged) break;
    }
    gains.row(i) = gain(p);
  }
  return gains;
}

Tracker::Tracker(const TrackerParams& params) : params_(params), gains_(LqrGainTable(params)) {}

States Tracker::Simulate(const Reference& ref, const Eigen::VectorXd& speed_mps,
                         const Eigen::VectorXd& accel_mps2,
                         const Eigen::VectorXd& steer_rad) const {
  const TrackerParams& params = params_;
  const Eigen::Index num_plans = ref.x.rows();
  const Eigen::Index n = ref.x.cols();
  CheckShape(ref.x, "x", num_plans, n);
  CheckShape(ref.y, "y", num_plans, n);
  CheckShape(ref.yaw, "yaw", num_plans, n);
  CheckShape(ref.speed, "speed", num_plans, n);
  CheckShape(ref.accel, "accel", num_plans, n);
  CheckShape(ref.curvature, "curvature", num_plans, n);
  for (const auto& [v, name] :
       {std::pair{&speed_mps, "speed_mps"}, std::pair{&accel_mps2, "accel_mps2"},
        std::pair{&steer_rad, "steer_rad"}}) {
    if (v->size() != num_plans) {
      std::ostringstream s;
      s << name << " must have " << num_plans << " entries (one per reference), got " << v->size();
      throw std::invalid_argument(s.str());
    }
  }
  for (Eigen::Index b = 0; b < num_plans; ++b) {
    if (!std::isfinite(speed_mps(b)) || speed_mps(b) <= -kGainSpeedStepMps) {
      std::ostringstream s;
      s << "speed_mps[" << b << "] must be finite and > -0.5 (standing or forward), got "
        << speed_mps(b);
      throw std::invalid_argument(s.str());
    }
    for (const auto& [v, name] :
         {std::pair{&accel_mps2, "accel_mps2"}, std::pair{&steer_rad, "steer_rad"}}) {
      if (!std::isfinite((*v)(b))) {
        std::ostringstream s;
        s << name << "[" << b << "] must be finite, got " << (*v)(b);
        throw std::invalid_argument(s.str());
      }
    }
  }
  const RowMatrix& gains = gains_;
  const double dt = params.dt_s;
  const double wb = params.wheel_base_m;
  const double lon_gain = params.lon_gain_per_s;
  const double lon_pos_gain = lon_gain * lon_gain / 4.0;  // critically damped position loop
  const double last = kGainTableSize - 1;
  constexpr double kPi = 3.14159265358979323846;
  // First-order lag per step (nuPlan's KinematicBicycleModel._update_commands); 1 = no lag.
  const double accel_gain = dt / (dt + params.accel_time_constant_s);
  const double steer_gain = dt / (dt + params.steering_time_constant_s);

  States out;
  for (RowMatrix* m : {&out.x, &out.y, &out.yaw, &out.speed, &out.accel, &out.steer}) {
    m->setZero(num_plans, n);
  }
  if (n == 0) return out;
  for (Eigen::Index b = 0; b < num_plans; ++b) {
    double x = 0.0, y = 0.0, yaw = 0.0, v = speed_mps(b);
    double accel = accel_mps2(b), steer = steer_rad(b);  // applied controls, lagged
    out.speed(b, 0) = v;
    for (Eigen::Index k = 0; k + 1 < n; ++k) {
      // Errors against the reference at the same time.
      const double ryaw = ref.yaw(b, k);
      const double cos_r = std::cos(ryaw), sin_r = std::sin(ryaw);
      const double ex = x - ref.x(b, k), ey = y - ref.y(b, k);
      const double e_lon = cos_r * ex + sin_r * ey;
      const double e_lat = cos_r * ey - sin_r * ex;
      const double e_yaw = FloorMod(yaw - ryaw + kPi, 2 * kPi) - kPi;
      // Gain interpolated over speed (v > -0.5, so the index truncates to 0..kGainTableSize-2).
      const double f = std::min(v / kGainSpeedStepMps, last - 1e-9);
      const int j = static_cast<int>(f);
      const double w = f - j;
      const int j1 = j + 1;
      const double g0 = gains(j, 0) * (1 - w) + gains(j1, 0) * w;
      const double g1 = gains(j, 1) * (1 - w) + gains(j1, 1) * w;
      // Feed-forward from params.feedforward_preview_steps ahead (against the actuator lag).
      const Eigen::Index kf = std::min<Eigen::Index>(k + params.feedforward_preview_steps, n - 1);
      const double steer_ff = std::atan(wb * ref.curvature(b, kf));
      double delta = steer_ff - (g0 * e_lat + g1 * e_yaw);
      delta = std::max(std::min(delta, params.max_steer_rad), -params.max_steer_rad);
      double a = ref.accel(b, kf) + lon_gain * (ref.speed(b, k) - v) - lon_pos_gain * e_lon;
      a = std::max(std::min(a, params.max_accel_mps2), params.min_accel_mps2);
      // Actuator lag, written so that a gain of 1 gives the command exactly.
      steer = (1.0 - steer_gain) * steer + steer_gain * delta;
      steer = std::max(std::min(steer, params.max_steer_rad), -params.max_steer_rad);
      accel = (1.0 - accel_gain) * accel + accel_gain * a;
      // No reversing: the plan's poses are forward motion; a braking car stops at 0.
      accel = std::max(std::min(accel, params.max_accel_mps2),
                       std::max(params.min_accel_mps2, -v / dt));
      out.accel(b, k) = accel;
      out.steer(b, k) = steer;
      const double x_next = x + v * std::cos(yaw) * dt;
      const double y_next = y + v * std::sin(yaw) * dt;
      const double yaw_next = yaw + v / wb * std::tan(steer) * dt;
      const double v_next = v + accel * dt;
      x = x_next, y = y_next, yaw = yaw_next, v = v_next;
      out.x(b, k + 1) = x;
      out.y(b, k + 1) = y;
      out.yaw(b, k + 1) = yaw;
      out.speed(b, k + 1) = v;
    }
    if (n > 1) {
      out.accel(b, n - 1) = out.accel(b, n - 2);
      out.steer(b, n - 1) = out.steer(b, n - 2);
    }
  }
  return out;
}

}  // namespace sng::pdm
