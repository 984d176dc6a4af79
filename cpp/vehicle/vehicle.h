// The ego vehicle: one definition of its size and limits for every part of the project.
//
// The world's SUMO ego car (python/sng/world), the PDM scorer's box and bicycle model
// (cpp/pdm, python/sng/eval), the runtime's collision check (cpp/runtime/planner_params.h) and
// the metadata of every exported model read these values (Python: sng.vehicle.EGO, bound from
// this header as sng._vehicle). Frame: the ego pose is the rear-axle centre, x forward, y left.
#pragma once

namespace sng {
namespace vehicle {

struct VehicleParams {
  double length_m;         // [m] bumper to bumper, > 0
  double width_m;          // [m] without mirrors, > 0
  double height_m;         // [m] > 0 (cameras and rendering)
  double rear_overhang_m;  // [m] rear bumper -> rear axle, in [0, length_m)
  double wheel_base_m;     // [m] rear axle -> front axle (kinematic bicycle), > 0
  double max_steer_rad;    // [rad] front-wheel steering limit, > 0
  double max_accel_mps2;   // [m/s^2] actuator limit, > 0
  double min_accel_mps2;   // [m/s^2] actuator limit (hardest braking), < 0

  // [m] rear axle -> box centre along x: length_m / 2 - rear_overhang_m.
  constexpr double rear_axle_to_center_m() const { return length_m / 2.0 - rear_overhang_m; }
  // [m] rear axle -> front bumper along x.
  constexpr double rear_axle_to_front_m() const { return length_m - rear_overhang_m; }
};

// The project's ego car: a compact passenger car. Actuator limits lie above NAVSIM's comfort
// bounds on purpose (the comfort metric, not the car, judges a plan).
inline constexpr VehicleParams kEgoVehicle{
    /*length_m=*/4.6,        /*width_m=*/1.85,        /*height_m=*/1.5,
    /*rear_overhang_m=*/0.9, /*wheel_base_m=*/2.7,    /*max_steer_rad=*/0.7,
    /*max_accel_mps2=*/6.0,  /*min_accel_mps2=*/-10.0};

}  // namespace vehicle
}  // namespace sng
