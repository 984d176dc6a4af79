#include "features/feature_config.h"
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
  return m;
}

}  // namespace runtime
}  // namespace sng
