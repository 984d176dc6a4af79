#include "features/feature_config.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace sng {
namespace features {
namespace {

std::string Meta(const std::string& image, const std::string& path) {
  return R"({"image_preprocessing": )" + image + R"(, "path": )" + path + "}";
}

const char kImage[] =
    R"({"width": 128, "height": 64, "channel_order": "RGB", "mean": [0.5, 0.5, 0.5],)"
    R"( "std": [0.25, 0.5, 1], "interpolation": "area", "decode": "reduced"})";
const char kPath[] = R"({"num_points": 8, "spacing_m": 5})";

TEST(FeatureConfigTest, ParsesTheMetadataBlocks) {
  const FeatureConfig c = ParseFeatureConfig(Meta(kImage, kPath));
  EXPECT_EQ(c.image.width, 128);
  EXPECT_EQ(c.image.height, 64);
  EXPECT_EQ(c.image.decode, Decode::kReduced);
  EXPECT_EQ(c.image.interpolation, Interpolation::kArea);
  EXPECT_FLOAT_EQ(c.image.std[0], 0.25f);
  EXPECT_EQ(c.sng.num_points, 8);
  EXPECT_DOUBLE_EQ(c.sng.spacing_m, 5.0);
  EXPECT_FALSE(c.sng.noise.enabled);
  // a file from before "decode" existed was trained on full decodes
  const std::string old = R"({"width": 4, "height": 4, "channel_order": "RGB", "mean": [0,0,0],)"
                          R"( "std": [1,1,1], "interpolation": "linear"})";
  EXPECT_EQ(ParseFeatureConfig(Meta(old, kPath)).image.decode, Decode::kFull);
}

TEST(FeatureConfigTest, LightsAreReadWhenTheInputSpecListsThem) {
  const std::string inputs =
      R"("input_spec": {"inputs": [{"name": "tbt_ids"}, {"name": "ego"}, {"name": "lights"}]})";
  auto meta = [](const std::string& extra) {
    return R"({"image_preprocessing": )" + std::string(kImage) + R"(, "path": )" + kPath +
           (extra.empty() ? "" : ", " + extra) + "}";
  };
  const LightFeatureParams defaults;
  const FeatureConfig without = ParseFeatureConfig(meta(""));
  EXPECT_FALSE(without.lights);
  EXPECT_DOUBLE_EQ(without.light_params.range_m, defaults.range_m);
  EXPECT_FALSE(ParseFeatureConfig(meta(R"("input_spec": {"inputs": [{"name": "ego"}]})")).lights);
  const FeatureConfig with = ParseFeatureConfig(meta(inputs));
  EXPECT_TRUE(with.lights);
  EXPECT_DOUBLE_EQ(with.light_params.range_m, defaults.range_m);
  EXPECT_DOUBLE_EQ(with.light_params.lateral_m, defaults.lateral_m);
  EXPECT_DOUBLE_EQ(with.light_params.nose_offset_m, defaults.nose_offset_m);
  // the "lights" block overrides the defaults, with or without the input
  const FeatureConfig custom =
      ParseFeatureConfig(meta(inputs + R"(, "lights": {"range_m": 60, "lateral_m": 3.5})"));
  EXPECT_TRUE(custom.lights);
  EXPECT_DOUBLE_EQ(custom.light_params.range_m, 60.0);
  EXPECT_DOUBLE_EQ(custom.light_params.lateral_m, 3.5);
  EXPECT_DOUBLE_EQ(custom.light_params.nose_offset_m, defaults.nose_offset_m);
  const FeatureConfig nose = ParseFeatureConfig(meta(R"("lights": {"nose_offset_m": 4})"));
  EXPECT_FALSE(nose.lights);
  EXPECT_DOUBLE_EQ(nose.light_params.nose_offset_m, 4.0);
  EXPECT_DOUBLE_EQ(nose.light_params.range_m, defaults.range_m);
}

TEST(FeatureConfigTest, BadFieldsAreNamed) {
  struct Case {
    std::string json;
    const char* field;
  };
  const std::string img_no_std = R"({"width": 4, "height": 4, "channel_order": "RGB",)"
                                 R"( "mean": [0,0,0], "interpolation": "area"})";
  const std::vector<Case> cases = {
      {R"({"path": {"num_points": 4, "spacing_m": 10}})",
       "metadata.json: missing key 'image_preprocessing'"},
      {Meta(kImage, "{}"), "metadata.json.path: missing key 'num_points'"},
      {Meta(kImage, R"({"num_points": 0, "spacing_m": 10})"), "metadata.json.path.num_points"},
      {Meta(kImage, R"({"num_points": 4, "spacing_m": -1})"), "metadata.json.path.spacing_m"},
      {Meta(img_no_std, kPath), "metadata.json.image_preprocessing: missing key 'std'"},
      {Meta(R"({"width": 0, "height": 4})", kPath), "metadata.json.image_preprocessing"},
      {"not json", "JSON"},
      {Meta(kImage, kPath + std::string(R"(, "lights": {"range_m": 0})")),
       "metadata.json.lights.range_m: 0 is not in (0, 1000]"},
      {Meta(kImage, kPath + std::string(R"(, "lights": {"range_m": 1001})")),
       "metadata.json.lights.range_m"},
      {Meta(kImage, kPath + std::string(R"(, "lights": {"lateral_m": 25})")),
       "metadata.json.lights.lateral_m: 25 is not in (0, 20]"},
      {Meta(kImage, kPath + std::string(R"(, "lights": {"lateral_m": "2"})")),
       "metadata.json.lights.lateral_m"},
      {Meta(kImage, kPath + std::string(R"(, "lights": {"nose_offset_m": -1})")),
       "metadata.json.lights.nose_offset_m"},
      {Meta(kImage, kPath + std::string(R"(, "lights": {"range": 50})")),
       "metadata.json.lights.range: unknown field"},
      {Meta(kImage, kPath + std::string(R"(, "lights": [80, 2])")), "metadata.json.lights"},
      {Meta(kImage, kPath + std::string(R"(, "input_spec": {"inputs": [{"nam": "x"}]})")),
       "metadata.json.input_spec.inputs"},
  };
  for (const Case& c : cases) {
    try {
      ParseFeatureConfig(c.json);
      ADD_FAILURE() << c.json;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace features
}  // namespace sng
