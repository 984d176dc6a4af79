#include "features/feature_config.h"

#include <cmath>
#include <stdexcept>

namespace sng {
namespace features {

using runtime::Json;

void FeatureConfig::Validate() const {
  sng.Validate();
  ValidateImageSpec(image);
  light_params.Validate();
}

ImageSpec ParseImageSpec(const Json& img, const std::string& wi) {
  ImageSpec spec;
  spec.width = static_cast<int>(img.At("width", wi).AsInt(wi + ".width"));
  spec.height = static_cast<int>(img.At("height", wi).AsInt(wi + ".height"));
  if (spec.width <= 0 || spec.height <= 0 || spec.width > 4096 || spec.height > 4096) {
    throw std::invalid_argument(wi + ": width/height must be in 1..4096, got " +
                                std::to_string(spec.width) + "x" + std::to_string(spec.height));
  }
  const std::string order = img.At("channel_order", wi).AsString(wi + ".channel_order");
  if (order != "RGB") {
    throw std::invalid_argument(wi + ".channel_order: expected 'RGB', got '" + order + "'");
  }
  spec.interpolation =
      ParseInterpolation(img.At("interpolation", wi).AsString(wi + ".interpolation"));
  // Files exported before "decode" existed were trained on full decodes.
  if (img.Has("decode")) spec.decode = ParseDecode(img.At("decode", wi).AsString(wi + ".decode"));
  for (const char* key : {"mean", "std"}) {
    const std::string wk = wi + "." + key;
    const auto& arr = img.At(key, wi).AsArray(wk);
    if (arr.size() != 3) {
      throw std::invalid_argument(wk + ": expected 3 values, got " + std::to_string(arr.size()));
    }
    for (size_t c = 0; c < 3; ++c) {
      const double v = arr[c].AsNumber(wk);
      if (!std::isfinite(v) || (std::string(key) == "std" && v <= 0.0)) {
        throw std::invalid_argument(wk + ": bad value " + std::to_string(v));
      }
      (std::string(key) == "mean" ? spec.mean : spec.std)[c] = static_cast<float>(v);
    }
  }
  return spec;
}

void ParsePathSpec(const Json& path, const std::string& wp, SngParams* params) {
  const int64_t n = path.At("num_points", wp).AsInt(wp + ".num_points");
  const double spacing_m = path.At("spacing_m", wp).AsNumber(wp + ".spacing_m");
  if (n < 1 || n > 256) {
    throw std::invalid_argument(wp + ".num_points: expected 1..256, got " + std::to_string(n));
  }
  if (!(spacing_m > 0.0 && spacing_m <= 100.0)) {
    throw std::invalid_argument(wp + ".spacing_m: expected (0, 100], got " +
                                std::to_string(spacing_m));
  }
  params->num_points = static_cast<int>(n);
  params->spacing_m = spacing_m;
}

bool ListsInput(const Json& doc, const std::string& w, const std::string& name) {
  if (!doc.Has("input_spec")) return false;
  const std::string what = w + ".input_spec.inputs";
  for (const Json& input : doc.At("input_spec", w).At("inputs", what).AsArray(what)) {
    if (input.At("name", what).AsString(what + "[].name") == name) return true;
  }
  return false;
}

LightFeatureParams ParseLightParams(const Json& block, const std::string& wl) {
  LightFeatureParams p;
  for (const auto& [key, value] : block.AsObject(wl)) {
    double* field = key == "range_m"         ? &p.range_m
                    : key == "lateral_m"     ? &p.lateral_m
                    : key == "nose_offset_m" ? &p.nose_offset_m
                                             : nullptr;
    if (field == nullptr) {
      throw std::invalid_argument(wl + "." + key +
                                  ": unknown field (known: range_m, lateral_m, nose_offset_m)");
    }
    *field = value.AsNumber(wl + "." + key);
  }
  try {
    p.Validate();
  } catch (const std::invalid_argument& e) {
    // "light_params.range_m: ..." -> "<where>.range_m: ..."
    const std::string msg = e.what();
    const std::string prefix = "light_params";
    throw std::invalid_argument(msg.rfind(prefix, 0) == 0 ? wl + msg.substr(prefix.size())
                                                          : wl + ": " + msg);
  }
  return p;
}

FeatureConfig ParseFeatureConfig(const std::string& metadata_json) {
  const Json doc = Json::Parse(metadata_json);
  const std::string w = "metadata.json";
  FeatureConfig config;
  config.image = ParseImageSpec(doc.At("image_preprocessing", w), w + ".image_preprocessing");
  ParsePathSpec(doc.At("path", w), w + ".path", &config.sng);
  config.lights = ListsInput(doc, w, "lights");
  if (doc.Has("lights")) config.light_params = ParseLightParams(doc.At("lights", w), w + ".lights");
  config.Validate();
  return config;
}

}  // namespace features
}  // namespace sng
