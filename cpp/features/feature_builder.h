// The model's inputs built once, for training, evaluation and the runtime (NAVSIM's feature
// builders are the pattern): the SNG (navigation path + mask, TBT text, command) at the ego pose,
// the TBT token ids, the ego channels and the preprocessed front image. Never sees ground truth.
//
//   FeatureBuilder builder(ParseFeatureConfig(metadata_json),
//                          std::make_shared<TokenEncoder>(TokenEncoder::FromJson(table_json)));
//   ModelFeatures f = builder.Build(route, pose, motion, s_hint, &image, noise_seed,
//                                   Counterfactual::kNone, &lights);
//
// One definition of every input (README "Model inputs" in cpp/features/):
// - TBT speed = hypot(vx, vy): the speed over ground whatever the heading of the velocity;
//   the datasets the shipped models were trained on used it (the runtime passed vx before).
// - ego = (vx, vy, ax, ay) in the ego frame, as given.
// - path noise (training) = the SNG core's PathNoise drawn from `noise_seed` when
//   config.sng.noise.enabled; the TBT is never noised.
// - lights = LightChannels(route, sng.localization.s, lights, config.light_params)
//   (light_features.h); no light list: [0, 0, 0, 1].
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "features/counterfactual.h"
#include "features/feature_config.h"
#include "features/image_preprocess.h"
#include "features/light_features.h"
#include "features/model_inputs.h"
#include "features/token_encoder.h"
#include "sng/sng.h"

namespace sng {
namespace features {

// The ego's motion, ego frame (x forward, y left).
struct EgoMotion {
  double vx = 0, vy = 0;  // [m/s]
  double ax = 0, ay = 0;  // [m/s^2]
};

struct ModelFeatures {
  Sng sng;             // the navigation the inputs were built from (localisation, path, TBT, text,
                       // command; the counterfactual's when one was asked for)
  ModelInputs inputs;  // the tensors, batch of one
};

class FeatureBuilder {
 public:
  // Throws std::invalid_argument for an invalid config or a null encoder.
  FeatureBuilder(FeatureConfig config, std::shared_ptr<const TokenEncoder> encoder);

  const FeatureConfig& config() const { return config_; }
  const TokenEncoder& encoder() const { return *encoder_; }

  // [m/s] the speed the TBT time is computed with: hypot(vx, vy).
  static double TbtSpeedMps(const EgoMotion& motion);
  // (vx, vy, ax, ay) as float32; throws std::invalid_argument naming a non-finite channel.
  static std::array<float, 4> EgoChannels(const EgoMotion& motion);

  // The SNG at the pose: localisation (with the hint), path (noised when the config says so,
  // from noise_seed), TBT at TbtSpeedMps(motion), text, command; then the counterfactual
  // (counterfactual.h: after the noise; localisation unchanged). Throws std::invalid_argument
  // on bad input (the field named).
  Sng Navigation(const Route& route, const Pose2& ego_pose, const EgoMotion& ego_motion,
                 std::optional<double> s_hint, uint64_t noise_seed,
                 Counterfactual counterfactual = Counterfactual::kNone) const;

  // TBT ids + mask of sng.text, path + mask (N = config.sng.num_points), command, into `inputs`.
  void EncodeNavigation(const Sng& sng, ModelInputs* inputs) const;

  // The preprocessed image, CHW float32 (PreprocessImage with config.image).
  std::vector<float> Image(const RawImage& image) const;

  // The light channels at the ego's arc length `s_ego` [m] (sng.localization.s): LightChannels
  // with config.light_params; `lights` null (no light information): [0, 0, 0, 1].
  std::array<float, kLightChannels> Lights(const Route& route, double s_ego,
                                           const std::vector<LightObservation>* lights) const;

  // Everything: Navigation + EncodeNavigation + EgoChannels + Image (inputs.image stays empty
  // when `image` is null) + Lights at the SNG's localisation when config.lights (inputs.lights
  // stays empty otherwise, whatever `lights` holds).
  ModelFeatures Build(const Route& route, const Pose2& ego_pose, const EgoMotion& ego_motion,
                      std::optional<double> s_hint, const RawImage* image, uint64_t noise_seed = 0,
                      Counterfactual counterfactual = Counterfactual::kNone,
                      const std::vector<LightObservation>* lights = nullptr) const;

 private:
  FeatureConfig config_;
  std::shared_ptr<const TokenEncoder> encoder_;
};

}  // namespace features
}  // namespace sng
