#include "features/feature_builder.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace sng {
namespace features {

FeatureBuilder::FeatureBuilder(FeatureConfig config, std::shared_ptr<const TokenEncoder> encoder)
    : config_(std::move(config)), encoder_(std::move(encoder)) {
  if (!encoder_) throw std::invalid_argument("FeatureBuilder: encoder is null");
  config_.Validate();
}

double FeatureBuilder::TbtSpeedMps(const EgoMotion& motion) {
  return std::hypot(motion.vx, motion.vy);
}

std::array<float, 4> FeatureBuilder::EgoChannels(const EgoMotion& motion) {
  const std::array<double, 4> v = {motion.vx, motion.vy, motion.ax, motion.ay};
  static const char* const kNames[4] = {"vx", "vy", "ax", "ay"};
  std::array<float, 4> out{};
  for (size_t i = 0; i < 4; ++i) {
    if (!std::isfinite(v[i])) {
      throw std::invalid_argument(std::string("ego_state.") + kNames[i] + ": " +
                                  std::to_string(v[i]) + " is not finite");
    }
    out[i] = static_cast<float>(v[i]);
  }
  return out;
}

Sng FeatureBuilder::Navigation(const Route& route, const Pose2& ego_pose,
                               const EgoMotion& ego_motion, std::optional<double> s_hint,
                               uint64_t noise_seed, Counterfactual counterfactual) const {
  EgoChannels(ego_motion);  // the same finiteness check as the ego input
  Sng sng = ComputeSng(route, ego_pose, TbtSpeedMps(ego_motion), s_hint, config_.sng, noise_seed);
  ApplyCounterfactual(counterfactual, &sng);
  return sng;
}

void FeatureBuilder::EncodeNavigation(const Sng& sng, ModelInputs* inputs) const {
  EncodedTbt tbt = encoder_->Encode(sng.text);
  inputs->tbt_ids = std::move(tbt.ids);
  inputs->tbt_mask = std::move(tbt.mask);
  const size_t n = static_cast<size_t>(config_.sng.num_points);
  const NavigationPath& path = sng.path;
  if (path.points.size() != n || path.mask.size() != n) {
    throw std::invalid_argument("sng.path: " + std::to_string(path.points.size()) + " points / " +
                                std::to_string(path.mask.size()) +
                                " mask values, the model takes " + std::to_string(n));
  }
  inputs->path.resize(2 * n);
  inputs->path_mask.resize(n);
  for (size_t i = 0; i < n; ++i) {
    inputs->path[2 * i] = static_cast<float>(path.points[i].x());
    inputs->path[2 * i + 1] = static_cast<float>(path.points[i].y());
    inputs->path_mask[i] = static_cast<float>(path.mask[i]);
  }
  inputs->command = static_cast<int64_t>(sng.command);
}

std::vector<float> FeatureBuilder::Image(const RawImage& image) const {
  return PreprocessImage(image, config_.image);
}

std::array<float, kLightChannels> FeatureBuilder::Lights(
    const Route& route, double s_ego, const std::vector<LightObservation>* lights) const {
  if (lights == nullptr) return NoLightChannels();
  return LightChannels(route, s_ego, *lights, config_.light_params);
}

ModelFeatures FeatureBuilder::Build(const Route& route, const Pose2& ego_pose,
                                    const EgoMotion& ego_motion, std::optional<double> s_hint,
                                    const RawImage* image, uint64_t noise_seed,
                                    Counterfactual counterfactual,
                                    const std::vector<LightObservation>* lights) const {
  ModelFeatures f;
  f.inputs.ego = EgoChannels(ego_motion);
  f.sng = Navigation(route, ego_pose, ego_motion, s_hint, noise_seed, counterfactual);
  EncodeNavigation(f.sng, &f.inputs);
  if (image != nullptr) f.inputs.image = Image(*image);
  if (config_.lights) {
    const std::array<float, kLightChannels> c = Lights(route, f.sng.localization.s, lights);
    f.inputs.lights.assign(c.begin(), c.end());
  }
  return f;
}

}  // namespace features
}  // namespace sng
