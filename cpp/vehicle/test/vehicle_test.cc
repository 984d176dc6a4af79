#include "vehicle/vehicle.h"

#include <gtest/gtest.h>

namespace sng::vehicle {
namespace {

TEST(VehicleTest, EgoVehicleIsAPlausibleCar) {
  constexpr VehicleParams v = kEgoVehicle;
  EXPECT_GT(v.length_m, 0.0);
  EXPECT_GT(v.width_m, 0.0);
  EXPECT_GT(v.height_m, 0.0);
  EXPECT_GE(v.rear_overhang_m, 0.0);
  EXPECT_LT(v.rear_overhang_m, v.length_m);
  // the front axle lies inside the box
  EXPECT_LT(v.wheel_base_m, v.length_m - v.rear_overhang_m);
  EXPECT_GT(v.max_steer_rad, 0.0);
  EXPECT_GT(v.max_accel_mps2, 0.0);
  EXPECT_LT(v.min_accel_mps2, 0.0);
}

TEST(VehicleTest, DerivedOffsets) {
  constexpr VehicleParams v{4.0, 2.0, 1.5, 1.0, 2.5, 0.5, 3.0, -8.0};
  static_assert(v.rear_axle_to_center_m() == 1.0);
  static_assert(v.rear_axle_to_front_m() == 3.0);
  EXPECT_DOUBLE_EQ(kEgoVehicle.rear_axle_to_center_m(), 1.4);
}

}  // namespace
}  // namespace sng::vehicle
