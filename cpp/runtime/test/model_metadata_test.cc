#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "runtime/model.h"
#include "runtime/planner_params.h"
#include "vehicle/vehicle.h"

namespace sng {
namespace runtime {
namespace {

std::string Meta(const std::string& extra) {
  return R"({"format_version": 1, "name": "m",
    "image_preprocessing": {"width": 8, "height": 4, "channel_order": "RGB",
      "interpolation": "area", "mean": [0, 0, 0], "std": [1, 1, 1]},
    "path": {"num_points": 4, "spacing_m": 10.0})" +
         extra + "}";
}

TEST(ModelMetadataTest, VehicleBlockIsOptional) {
  const ModelMetadata m = ParseModelMetadata(Meta(""));
  EXPECT_FALSE(m.has_vehicle);
  EXPECT_EQ(VehicleMismatch(m, 1.0, 1.0, 0.0), "");
}

TEST(ModelMetadataTest, VehicleOfTheDefaultParamsMatchesTheProjectsVehicle) {
  const vehicle::VehicleParams& v = vehicle::kEgoVehicle;
  const ModelMetadata m = ParseModelMetadata(
      Meta(R"(, "vehicle": {"length_m": )" + std::to_string(v.length_m) + R"(, "width_m": )" +
           std::to_string(v.width_m) + R"(, "rear_axle_to_center_m": )" +
           std::to_string(v.rear_axle_to_center_m()) + "}"));
  EXPECT_TRUE(m.has_vehicle);
  const PlannerParams p;
  EXPECT_EQ(VehicleMismatch(m, p.ego_length_m, p.ego_width_m, p.ego_rear_axle_to_center_m), "");
  const std::string other = VehicleMismatch(m, 4.9, 2.0, 1.45);
  EXPECT_NE(other.find("ego_length_m = 4.9"), std::string::npos) << other;
}

TEST(ModelMetadataTest, LightsInputAndBlock) {
  const ModelMetadata plain = ParseModelMetadata(Meta(""));
  EXPECT_FALSE(plain.reads_lights);
  EXPECT_FALSE(FeatureConfigOf(plain).lights);
  const std::string inputs =
      R"(, "input_spec": {"inputs": [{"name": "ego"}, {"name": "image_front_narrow"},)"
      R"( {"name": "lights"}]})";
  const ModelMetadata m = ParseModelMetadata(Meta(inputs));
  EXPECT_TRUE(m.reads_lights);
  EXPECT_TRUE(m.reads_front_narrow);
  const features::LightFeatureParams defaults;
  EXPECT_DOUBLE_EQ(m.light_params.range_m, defaults.range_m);
  EXPECT_DOUBLE_EQ(m.light_params.nose_offset_m, defaults.nose_offset_m);
  const ModelMetadata custom =
      ParseModelMetadata(Meta(inputs + R"(, "lights": {"range_m": 50, "lateral_m": 1.5})"));
  const features::FeatureConfig c = FeatureConfigOf(custom);
  EXPECT_TRUE(c.lights);
  EXPECT_DOUBLE_EQ(c.light_params.range_m, 50.0);
  EXPECT_DOUBLE_EQ(c.light_params.lateral_m, 1.5);
  EXPECT_NO_THROW(c.Validate());
  try {
    ParseModelMetadata(Meta(inputs + R"(, "lights": {"lateral_m": 0})"));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("metadata.json.lights.lateral_m"), std::string::npos)
        << e.what();
  }
}

TEST(ModelMetadataTest, BadVehicleNamesTheField) {
  try {
    ParseModelMetadata(Meta(R"(, "vehicle": {"length_m": 4.6, "width_m": "wide",
                                "rear_axle_to_center_m": 1.4})"));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("metadata.json.vehicle.width_m"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseModelMetadata(Meta(R"(, "vehicle": {"length_m": -1, "width_m": 2,
                                         "rear_axle_to_center_m": 1})")),
               std::invalid_argument);
}

}  // namespace
}  // namespace runtime
}  // namespace sng
