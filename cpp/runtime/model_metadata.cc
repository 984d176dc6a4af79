#include <cmath>
#include <stdexcept>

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

  const std::string wi = w + ".image_preprocessing";
  const Json& img = doc.At("image_preprocessing", w);
  m.image.width = static_cast<int>(img.At("width", wi).AsInt(wi + ".width"));
  m.image.height = static_cast<int>(img.At("height", wi).AsInt(wi + ".height"));
  if (m.image.width <= 0 || m.image.height <= 0 || m.image.width > 4096 ||
      m.image.height > 4096) {
    throw std::invalid_argument(wi + ": width/height must be in 1..4096, got " +
                                std::to_string(m.image.width) + "x" +
                                std::to_string(m.image.height));
  }
  const std::string order = img.At("channel_order", wi).AsString(wi + ".channel_order");
  if (order != "RGB") {
    throw std::invalid_argument(wi + ".channel_order: expected 'RGB', got '" + order + "'");
  }
  m.image.interpolation =
      ParseInterpolation(img.At("interpolation", wi).AsString(wi + ".interpolation"));
  // Files exported before "decode" existed were trained on full decodes.
  if (img.Has("decode")) {
    m.image.decode = ParseDecode(img.At("decode", wi).AsString(wi + ".decode"));
  }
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
      (std::string(key) == "mean" ? m.image.mean : m.image.std)[c] = static_cast<float>(v);
    }
  }

  const std::string wp = w + ".path";
  const Json& path = doc.At("path", w);
  m.path_num_points = static_cast<int>(path.At("num_points", wp).AsInt(wp + ".num_points"));
  m.path_spacing_m = path.At("spacing_m", wp).AsNumber(wp + ".spacing_m");
  if (m.path_num_points < 1 || m.path_num_points > 256) {
    throw std::invalid_argument(wp + ".num_points: expected 1..256, got " +
                                std::to_string(m.path_num_points));
  }
  if (!(m.path_spacing_m > 0.0 && m.path_spacing_m <= 100.0)) {
    throw std::invalid_argument(wp + ".spacing_m: expected (0, 100], got " +
                                std::to_string(m.path_spacing_m));
  }
  return m;
}

}  // namespace runtime
}  // namespace sng
