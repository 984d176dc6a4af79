#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "features/feature_config.h"
#include "runtime/answer_model.h"
#include "runtime/json.h"
#include "runtime/model.h"

namespace sng {
namespace runtime {

ModelMetadata ParseModelMetadata(const std::string& json_text) {
  const Json doc = Json::Parse(json_text);
  const std::string w = "metadata.json";
  ModelMetadata m;
  m.format_version = static_cast<int>(doc.At("format_version", w).AsInt(w + ".format_version"));
  m.name = doc.At("name", w).AsString(w + ".name");
  if (doc.Has("torch_version")) m.torch_version = doc.At("torch_version", w).AsString(w);

  m.image = features::ParseImageSpec(doc.At("image_preprocessing", w), w + ".image_preprocessing");
  SngParams path;
  features::ParsePathSpec(doc.At("path", w), w + ".path", &path);
  m.path_num_points = path.num_points;
  m.path_spacing_m = path.spacing_m;
  if (doc.Has("input_spec")) {
    const std::string what = w + ".input_spec.inputs";
    for (const Json& input : doc.At("input_spec", w).At("inputs", what).AsArray(what)) {
      const std::string& name = input.At("name", what).AsString(what + "[].name");
      if (name == "image_front_narrow") {
        m.reads_front_narrow = true;
      } else if (name == "lights") {
        m.reads_lights = true;
      } else if (name.rfind("image_", 0) == 0) {
        throw std::invalid_argument(what + ": input '" + name +
                                    "' is a camera this runtime does not know (known: image, "
                                    "image_front_narrow)");
      }
    }
  }
  if (doc.Has("lights")) {
    m.light_params = features::ParseLightParams(doc.At("lights", w), w + ".lights");
  }
  if (doc.Has("vehicle")) {
    const std::string wv = w + ".vehicle";
    const Json& v = doc.At("vehicle", w);
    m.has_vehicle = true;
    m.vehicle_length_m = v.At("length_m", wv).AsNumber(wv + ".length_m");
    m.vehicle_width_m = v.At("width_m", wv).AsNumber(wv + ".width_m");
    m.vehicle_rear_axle_to_center_m =
        v.At("rear_axle_to_center_m", wv).AsNumber(wv + ".rear_axle_to_center_m");
    if (!(m.vehicle_length_m > 0.0) || !(m.vehicle_width_m > 0.0) ||
        !std::isfinite(m.vehicle_length_m) || !std::isfinite(m.vehicle_width_m) ||
        !std::isfinite(m.vehicle_rear_axle_to_center_m)) {
      throw std::invalid_argument(wv +
                                  ": length_m and width_m must be finite and > 0, "
                                  "rear_axle_to_center_m finite");
    }
  }
  return m;
}

std::string VehicleMismatch(const ModelMetadata& meta, double ego_length_m, double ego_width_m,
                            double ego_rear_axle_to_center_m) {
  constexpr double kToleranceM = 1e-3;
  if (!meta.has_vehicle) return "";
  if (std::fabs(meta.vehicle_length_m - ego_length_m) <= kToleranceM &&
      std::fabs(meta.vehicle_width_m - ego_width_m) <= kToleranceM &&
      std::fabs(meta.vehicle_rear_axle_to_center_m - ego_rear_axle_to_center_m) <= kToleranceM) {
    return "";
  }
  std::ostringstream s;
  s << "the model '" << meta.name << "' plans for a " << meta.vehicle_length_m << " x "
    << meta.vehicle_width_m << " m car (rear axle " << meta.vehicle_rear_axle_to_center_m
    << " m behind its centre), the collision check uses ego_length_m = " << ego_length_m
    << ", ego_width_m = " << ego_width_m
    << ", ego_rear_axle_to_center_m = " << ego_rear_axle_to_center_m;
  return s.str();
}

QaMetadata ParseQaMetadata(const std::string& metadata_json) {
  const Json doc = Json::Parse(metadata_json);
  if (!doc.Has("qa")) {
    throw std::invalid_argument(
        "metadata.json has no 'qa' block (the file was exported without model.qa: it cannot "
        "explain)");
  }
  const std::string w = "metadata.json.qa";
  const Json& qa = doc.At("qa", "metadata.json");
  QaMetadata m;
  m.max_prompt_tokens = static_cast<int>(qa.At("max_prompt_tokens", w).AsInt(w));
  m.max_answer_tokens = static_cast<int>(qa.At("max_answer_tokens", w).AsInt(w));
  for (const auto& [key, v] : {std::pair{"max_prompt_tokens", m.max_prompt_tokens},
                               std::pair{"max_answer_tokens", m.max_answer_tokens}}) {
    if (v < 2 || v > 4096) {
      throw std::invalid_argument(w + "." + key + ": expected 2..4096, got " + std::to_string(v));
    }
  }
  for (const auto& [type, text] : qa.At("prompts", w).AsObject(w + ".prompts")) {
    m.prompts[type] = text.AsString(w + ".prompts." + type);
  }
  if (m.prompts.empty()) throw std::invalid_argument(w + ".prompts: empty");
  return m;
}

}  // namespace runtime
}  // namespace sng
