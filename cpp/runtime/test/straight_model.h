// Test double for the TorchScript model, shared by the planner and node tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "runtime/model.h"

namespace sng {
namespace runtime {

// A model that drives straight ahead at the ego speed, drifting sideways at drift_mps (test double
// for the TorchScript model).
class StraightModel : public TrajectoryModel {
 public:
  StraightModel() {
    meta_.name = "straight";
    meta_.image.width = 16;
    meta_.image.height = 8;
    meta_.path_num_points = 4;
    meta_.path_spacing_m = 10.0;
    encoder_ = TokenEncoder::FromJson(
        R"({"max_tokens": 8, "bos": 2, "eos": 3, "pad": 0, "unk": 1, "pre_tokenizer": )"
        R"("ascii-only; split on ASCII whitespace [ \\t\\n\\v\\f\\r]; each of the characters )"
        R"(( ) , . : is a word of its own wherever it occurs; case kept", "words": {}})");
  }
  // A model that also reads the narrow front camera (ModelMetadata::reads_front_narrow).
  void ReadFrontNarrow() { meta_.reads_front_narrow = true; }
  // A model that also reads the light channels (ModelMetadata::reads_lights) with `params`.
  void ReadLights(const features::LightFeatureParams& params = {}) {
    meta_.reads_lights = true;
    meta_.light_params = params;
  }
  const ModelMetadata& metadata() const override { return meta_; }
  const TokenEncoder& encoder() const override { return encoder_; }
  ModelPlan Predict(const ModelInputs& in) override {
    last = in;
    if (fail) throw std::runtime_error("boom");
    if (!fixed_plan.empty()) return fixed_plan;
    ModelPlan p(8);
    for (size_t k = 0; k < 8; ++k) {
      const double t = 0.5 * (k + 1.0);
      const double v = in.ego[0] * speed_scale;
      p[k] = {v * t, drift_mps * t, std::atan2(drift_mps, std::max(v, 0.1))};
    }
    if (nan) p[3][1] = std::nan("");
    if (huge != 0) p[3][0] = huge;
    return p;
  }
  ModelInputs last;
  bool fail = false, nan = false;
  double huge = 0;         // nonzero: pose 3's x [m]
  double drift_mps = 0;    // [m/s] sideways drift to the left (a plan that leaves the corridor)
  double speed_scale = 1;  // [-] the plan's speed over the ego's
  ModelPlan fixed_plan;    // non-empty: returned as it is (ego frame x, y, yaw per pose)

 private:
  ModelMetadata meta_;
  TokenEncoder encoder_;
};

}  // namespace runtime
}  // namespace sng
