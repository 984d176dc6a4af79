// Plan tracking for the PDM score: a kinematic bicycle model driven by an LQR lateral controller
// (gain table over speed) and a feed-forward + PD longitudinal one, at a fixed step, batched over
// B references. The commands reach the car through nuPlan's first-order actuator lag (its
// KinematicBicycleModel). The one implementation behind python/sng/eval/simulation.py.
#pragma once

#include <Eigen/Core>

#include "vehicle/vehicle.h"

namespace sng::pdm {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Tracker tuning, and the car's limits and wheel base (defaults: vehicle::kEgoVehicle; python:
// TrackerConfig + sng.vehicle.EGO).
struct TrackerParams {
  double dt_s = 0.1;            // [s] simulation step, > 0
  double lat_q_offset = 1.0;    // [1/m^2] LQR weight on the lateral error, >= 0
  double lat_q_heading = 4.0;   // [1/rad^2] LQR weight on the heading error, >= 0
  double lat_r_steer = 2.0;     // [1/rad^2] LQR weight on steering, > 0
  double lon_gain_per_s = 2.0;  // [1/s] speed error -> acceleration
  double max_steer_rad = vehicle::kEgoVehicle.max_steer_rad;    // [rad] steering limit, > 0
  double max_accel_mps2 = vehicle::kEgoVehicle.max_accel_mps2;  // [m/s^2] actuator limit
  // [m/s^2] actuator limit (braking), <= max_accel_mps2
  double min_accel_mps2 = vehicle::kEgoVehicle.min_accel_mps2;
  double wheel_base_m = vehicle::kEgoVehicle.wheel_base_m;  // [m] bicycle-model wheel base, > 0
  // [s] first-order lag of the applied acceleration / steering angle behind the commanded one
  // (nuPlan's KinematicBicycleModel: 0.2 and 0.05), >= 0; 0 = applied instantly (no lag).
  double accel_time_constant_s = 0.2;
  double steering_time_constant_s = 0.05;
  // Steps ahead from which the feed-forward (reference acceleration and curvature) is taken:
  // the lag delays a command by about tau / dt steps, and a feed-forward taken that far ahead
  // arrives on time (NAVSIM's LQR tracker anticipates in the same way over its 10-step horizon).
  // 0..100; 0 = the feed-forward of the current step.
  int feedforward_preview_steps = 2;
};

// Throws std::invalid_argument naming the field and its value when a parameter is out of range.
void ValidateTrackerParams(const TrackerParams& params);

// Speeds of the gain table: 0, 0.5, ..., 40 m/s.
constexpr int kGainTableSize = 81;
constexpr double kGainSpeedStepMps = 0.5;

// (kGainTableSize, 2) steady-state LQR gains on (lateral error, heading error) of the discrete
// kinematic error model x' = [[1, v dt], [0, 1]] x + [0, v dt / L] u, one row per table speed
// (speeds below 1 m/s use the 1 m/s gain). Riccati iteration until no entry of P moves by 1e-10
// (500 iterations at most).
RowMatrix LqrGainTable(const TrackerParams& params);

// Time-indexed reference (B, N): pose, speed, acceleration and curvature at t = 0, dt, ...
struct Reference {
  RowMatrix x, y, yaw;  // [m], [m], [rad]
  RowMatrix speed;      // [m/s]
  RowMatrix accel;      // [m/s^2] along the path
  RowMatrix curvature;  // [1/m] left positive
};

// Simulated ego (B, N): rear-axle pose, speed and the controls applied (after the actuator lag)
// from each step (the last step repeats the controls of the one before).
struct States {
  RowMatrix x, y, yaw, speed, accel, steer;
};

// The tracker of one parameter set: validates the parameters and computes the gain table once.
class Tracker {
 public:
  explicit Tracker(const TrackerParams& params);

  const TrackerParams& params() const { return params_; }
  const RowMatrix& gains() const { return gains_; }

  // Tracks each reference row from the origin, heading 0, at speed_mps(b), with the actuators'
  // state at t = 0: applied acceleration accel_mps2(b) [m/s^2] and steering angle steer_rad(b)
  // [rad, left positive]. Each step k the controller's command c_k (limited to the actuator
  // limits) moves the applied value u by u_k = u_{k-1} + dt / (dt + tau) (c_k - u_{k-1}),
  // u_{-1} = the initial state; u_k is then limited again (steering to +-max_steer_rad,
  // acceleration to [min_accel_mps2, max_accel_mps2] and to >= -v_k / dt: no reversing) and
  // drives step k -> k + 1. Throws std::invalid_argument when the reference arrays differ in
  // shape, speed_mps, accel_mps2 or steer_rad has not B entries, a speed is not finite or
  // <= -0.5 m/s, an initial acceleration or steering angle is not finite, or a reference value
  // is not finite.
  States Simulate(const Reference& reference, const Eigen::VectorXd& speed_mps,
                  const Eigen::VectorXd& accel_mps2, const Eigen::VectorXd& steer_rad) const;

 private:
  TrackerParams params_;
  RowMatrix gains_;
};

}  // namespace sng::pdm
