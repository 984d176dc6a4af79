// Python bindings of the ego vehicle: module sng._vehicle (read through sng.vehicle).
#include <pybind11/pybind11.h>

#include "vehicle/vehicle.h"

namespace py = pybind11;

namespace sng::vehicle {

PYBIND11_MODULE(_vehicle, m) {
  m.doc() = "The ego vehicle's size and limits (cpp/vehicle/vehicle.h)";
  py::class_<VehicleParams>(m, "VehicleParams")
      .def_readonly("length_m", &VehicleParams::length_m)
      .def_readonly("width_m", &VehicleParams::width_m)
      .def_readonly("height_m", &VehicleParams::height_m)
      .def_readonly("rear_overhang_m", &VehicleParams::rear_overhang_m)
      .def_readonly("wheel_base_m", &VehicleParams::wheel_base_m)
      .def_readonly("max_steer_rad", &VehicleParams::max_steer_rad)
      .def_readonly("max_accel_mps2", &VehicleParams::max_accel_mps2)
      .def_readonly("min_accel_mps2", &VehicleParams::min_accel_mps2)
      .def_property_readonly("rear_axle_to_center_m", &VehicleParams::rear_axle_to_center_m)
      .def_property_readonly("rear_axle_to_front_m", &VehicleParams::rear_axle_to_front_m);
  m.attr("kEgoVehicle") = kEgoVehicle;
}

}  // namespace sng::vehicle
