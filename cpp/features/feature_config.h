// What the feature builder needs to know about a model: its navigation-path input, its image
// preprocessing, whether it reads the light channels, and (training only) the path noise. Read
// from the model file's metadata.json, whose blocks "path", "image_preprocessing", "input_spec"
// and "lights" are written by sng/training/export.py.
#pragma once

#include <string>

#include "features/image_preprocess.h"
#include "features/light_features.h"
#include "runtime/json.h"
#include "sng/sng_params.h"

namespace sng {
namespace features {

struct FeatureConfig {
  // num_points / spacing_m: the model's path input (metadata "path"); noise: the training path
  // noise (off for evaluation and the runtime); the other fields: the SNG core's defaults.
  SngParams sng;
  ImageSpec image;  // metadata "image_preprocessing"
  // The model reads the light channels (metadata input_spec.inputs lists "lights"): Build fills
  // ModelInputs.lights. light_params: metadata "lights" (absent: the defaults); used whenever
  // light channels are computed, also for a model that does not read them (training).
  bool lights = false;
  LightFeatureParams light_params;

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

// metadata.json text -> FeatureConfig (noise off, SNG defaults otherwise). Throws
// std::invalid_argument naming the missing or bad field ("metadata.json.path.num_points: ...").
FeatureConfig ParseFeatureConfig(const std::string& metadata_json);

// The "image_preprocessing" block: {width, height (1..4096), channel_order "RGB", mean[3],
// std[3] (> 0), interpolation "area" | "linear", decode "full" | "reduced" (absent: "full", the
// files exported before it existed)}. `where` names the block in error messages.
ImageSpec ParseImageSpec(const runtime::Json& block, const std::string& where);

// Whether metadata `doc`'s input_spec.inputs (absent: none) lists an input named `name`.
// `where` names the document in error messages.
bool ListsInput(const runtime::Json& doc, const std::string& where, const std::string& name);

// The optional "lights" block {range_m, lateral_m, nose_offset_m} (each optional, the defaults
// otherwise; any other key is an error) into LightFeatureParams, validated. `where` names the
// block ("metadata.json.lights.range_m: ...").
LightFeatureParams ParseLightParams(const runtime::Json& block, const std::string& where);

// The "path" block {num_points (1..256), spacing_m ((0, 100])} into params.num_points and
// params.spacing_m.
void ParsePathSpec(const runtime::Json& block, const std::string& where, SngParams* params);

}  // namespace features
}  // namespace sng
