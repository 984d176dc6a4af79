#include "features/feature_builder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

namespace sng {
namespace features {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const char kRule[] =
    "ascii-only; split on ASCII whitespace [ \\\\t\\\\n\\\\v\\\\f\\\\r]; each of the characters "
    "( ) , . : is a word of its own wherever it occurs; case kept";

std::shared_ptr<const TokenEncoder> Encoder() {
  return std::make_shared<const TokenEncoder>(TokenEncoder::FromJson(
      std::string(
          R"({"max_tokens": 16, "bos": 2, "eos": 3, "pad": 0, "unk": 1, "pre_tokenizer": ")") +
      kRule + R"(", "words": {"In": [4], "turn": [5], "left": [6], "m": [7], ".": [8]}})"));
}

FeatureConfig Config(int num_points = 4, double spacing_m = 10.0) {
  FeatureConfig c;
  c.sng.num_points = num_points;
  c.sng.spacing_m = spacing_m;
  c.image.width = 8;
  c.image.height = 4;
  c.image.mean = {0.5f, 0.5f, 0.5f};
  c.image.std = {0.5f, 0.5f, 0.5f};
  return c;
}

// East along y = 0 for 100 m, then north for 100 m; a left turn at s = 100 m.
Route LeftTurn() {
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i <= 100; ++i) pts.emplace_back(i, 0.0);
  for (int i = 1; i <= 100; ++i) pts.emplace_back(100.0, i);
  return Route(pts, {{100, Action::kTurnLeft, Hint::kNone, 0}});
}

RawImage Rgb(int w, int h, uint8_t v) {
  RawImage im;
  im.width = w;
  im.height = h;
  im.encoding = ImageEncoding::kRgb8;
  im.data.assign(static_cast<size_t>(w) * h * 3, v);
  return im;
}

TEST(FeatureBuilderTest, BuildsEveryInput) {
  const FeatureBuilder builder(Config(), Encoder());
  const RawImage image = Rgb(16, 8, 255);
  const ModelFeatures f =
      builder.Build(LeftTurn(), Pose2{20, 0, 0}, EgoMotion{6, 8, 0.5, -0.25}, 20.0, &image);
  // TBT speed hypot(6, 8) = 10 m/s: 80 m -> 8 s
  EXPECT_EQ(f.sng.text, "In 80 m (8 s), turn left.");
  EXPECT_DOUBLE_EQ(f.sng.tbt.time_s, 8.0);
  ASSERT_EQ(f.inputs.tbt_ids.size(), 16u);
  EXPECT_EQ(std::vector<int64_t>(f.inputs.tbt_ids.begin(), f.inputs.tbt_ids.begin() + 5),
            (std::vector<int64_t>{2, 4, 1, 7, 1}));  // bos In 80(unk) m ((unk)
  EXPECT_EQ(f.inputs.tbt_mask[0], 1);
  EXPECT_EQ(f.inputs.tbt_mask[15], 0);
  EXPECT_EQ(f.inputs.path, (std::vector<float>{10, 0, 20, 0, 30, 0, 40, 0}));
  EXPECT_EQ(f.inputs.path_mask, (std::vector<float>{1, 1, 1, 1}));
  EXPECT_EQ(f.inputs.command, static_cast<int64_t>(Command::kForward));
  EXPECT_EQ(f.inputs.ego, (std::array<float, 4>{6, 8, 0.5f, -0.25f}));
  ASSERT_EQ(f.inputs.image.size(), 3u * 8 * 4);
  for (float v : f.inputs.image) EXPECT_FLOAT_EQ(v, 1.0f);
  // Without an image the rest is the same and the image stays empty.
  const ModelFeatures g =
      builder.Build(LeftTurn(), Pose2{20, 0, 0}, EgoMotion{6, 8, 0.5, -0.25}, 20.0, nullptr);
  EXPECT_TRUE(g.inputs.image.empty());
  EXPECT_EQ(g.inputs.tbt_ids, f.inputs.tbt_ids);
  EXPECT_EQ(g.inputs.path, f.inputs.path);
}

TEST(FeatureBuilderTest, TbtSpeedIsTheSpeedOverGround) {
  struct Case {
    double vx, vy, speed;
  };
  for (const Case& c : std::vector<Case>{{3, 4, 5}, {-3, 4, 5}, {0, 0, 0}, {10, 0, 10}}) {
    EXPECT_DOUBLE_EQ(FeatureBuilder::TbtSpeedMps(EgoMotion{c.vx, c.vy, 0, 0}), c.speed);
  }
}

TEST(FeatureBuilderTest, PathSizesFollowTheConfig) {
  // degenerate and large sizes; the route end pads with mask 0
  for (int n : {1, 2, 3, 100}) {
    const FeatureBuilder builder(Config(n, 5.0), Encoder());
    const ModelFeatures f =
        builder.Build(LeftTurn(), Pose2{20, 0, 0}, EgoMotion{}, std::nullopt, nullptr);
    ASSERT_EQ(f.inputs.path.size(), 2u * n);
    ASSERT_EQ(f.inputs.path_mask.size(), static_cast<size_t>(n));
    EXPECT_FLOAT_EQ(f.inputs.path[0], 5.0f);
    const int real = std::min(n, 36);  // 180 m of route ahead at 5 m spacing
    for (int i = 0; i < n; ++i) EXPECT_EQ(f.inputs.path_mask[i], i < real ? 1.0f : 0.0f) << i;
  }
}

TEST(FeatureBuilderTest, NoiseUsesTheSeedAndOnlyWhenEnabled) {
  FeatureConfig noisy = Config();
  noisy.sng.noise.enabled = true;
  const FeatureBuilder clean(Config(), Encoder()), builder(noisy, Encoder());
  auto path = [](const FeatureBuilder& b, uint64_t seed) {
    return b.Build(LeftTurn(), Pose2{20, 0, 0}, EgoMotion{10, 0, 0, 0}, 20.0, nullptr, seed)
        .inputs.path;
  };
  EXPECT_EQ(path(clean, 1), path(clean, 2));
  EXPECT_EQ(path(builder, 7), path(builder, 7));
  EXPECT_NE(path(builder, 7), path(builder, 8));
  EXPECT_NE(path(builder, 7), path(clean, 7));
  // equal to the SNG core's noisy path for that seed: the noise is the core's PathNoise
  const Sng want = ComputeSng(LeftTurn(), Pose2{20, 0, 0}, 10.0, 20.0, noisy.sng, 7);
  EXPECT_FLOAT_EQ(path(builder, 7)[1], static_cast<float>(want.path.points[0].y()));
}

TEST(FeatureBuilderTest, RejectsBadInputNamingTheField) {
  const FeatureBuilder builder(Config(), Encoder());
  struct Case {
    EgoMotion motion;
    Pose2 pose;
    const char* message;
  };
  for (const Case& c : std::vector<Case>{{{kNaN, 0, 0, 0}, {0, 0, 0}, "ego_state.vx"},
                                         {{0, 0, 0, kNaN}, {0, 0, 0}, "ego_state.ay"},
                                         {{0, 0, 0, 0}, {kNaN, 0, 0}, "ego"}}) {
    try {
      builder.Build(LeftTurn(), c.pose, c.motion, std::nullopt, nullptr);
      ADD_FAILURE() << c.message;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(c.message, 0), 0u) << e.what();
    }
  }
  RawImage bad = Rgb(4, 4, 0);
  bad.data.pop_back();
  EXPECT_THROW(builder.Build(LeftTurn(), Pose2{0, 0, 0}, EgoMotion{}, std::nullopt, &bad),
               std::invalid_argument);
  EXPECT_THROW(FeatureBuilder(Config(), nullptr), std::invalid_argument);
  FeatureConfig no_size = Config();
  no_size.image.width = 0;
  EXPECT_THROW(FeatureBuilder(no_size, Encoder()), std::invalid_argument);
  FeatureConfig bad_path = Config(0);
  EXPECT_THROW(FeatureBuilder(bad_path, Encoder()), std::invalid_argument);
}

TEST(FeatureBuilderTest, LightsAreBuiltOnlyForAModelThatReadsThem) {
  FeatureConfig reads = Config();
  reads.lights = true;
  reads.light_params.nose_offset_m = 4.0;
  const FeatureBuilder builder(reads, Encoder()), plain(Config(), Encoder());
  // rear axle at (20, 0), s = 20: nose at 24; a red line at x = 54 is 30 m ahead
  const std::vector<LightObservation> lights = {{54, 0.5, LightColor::kRed},
                                                {44, 0, LightColor::kUnknown}};
  const ModelFeatures f = builder.Build(LeftTurn(), Pose2{20, 0, 0}, EgoMotion{}, 20.0, nullptr, 0,
                                        Counterfactual::kNone, &lights);
  EXPECT_EQ(f.inputs.lights, (std::vector<float>{1, 0, 0, 30.0f / 80.0f}));
  // the same as LightChannels at the SNG's localisation
  const std::array<float, kLightChannels> want =
      LightChannels(LeftTurn(), f.sng.localization.s, lights, reads.light_params);
  EXPECT_EQ(f.inputs.lights, std::vector<float>(want.begin(), want.end()));
  // no light list: no light ahead
  EXPECT_EQ(builder.Build(LeftTurn(), Pose2{20, 0, 0}, EgoMotion{}, 20.0, nullptr).inputs.lights,
            (std::vector<float>{0, 0, 0, 1}));
  // a model without the input gets no channels, whatever the list holds
  EXPECT_TRUE(plain
                  .Build(LeftTurn(), Pose2{20, 0, 0}, EgoMotion{}, 20.0, nullptr, 0,
                         Counterfactual::kNone, &lights)
                  .inputs.lights.empty());
  EXPECT_EQ(plain.Lights(LeftTurn(), 20.0, nullptr), (std::array<float, 4>{0, 0, 0, 1}));
  // the config's light params are validated with the rest
  FeatureConfig bad = reads;
  bad.light_params.range_m = 0.0;
  EXPECT_THROW(FeatureBuilder(bad, Encoder()), std::invalid_argument);
}

TEST(FeatureBuilderTest, EncodedBytesEqualDeclaredImage) {
  cv::Mat bgr(8, 16, CV_8UC3, cv::Scalar(10, 120, 240));
  std::vector<uint8_t> jpeg;
  cv::imencode(".jpg", bgr, jpeg);
  RawImage declared;
  declared.width = 16;
  declared.height = 8;
  declared.encoding = ImageEncoding::kJpeg;
  declared.data = jpeg;
  const FeatureBuilder builder(Config(), Encoder());
  EXPECT_EQ(builder.Image(EncodedImage(jpeg)), builder.Image(declared));
}

}  // namespace
}  // namespace features
}  // namespace sng
