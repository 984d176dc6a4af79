// The exported trajectory model behind one small interface. Only torch_model.cc includes torch
// headers (a torch translation unit takes ~30 s to compile); everything else sees this file.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "features/feature_config.h"
#include "features/model_inputs.h"
#include "runtime/image_preprocess.h"
#include "runtime/token_encoder.h"

namespace sng {
namespace runtime {

// What the runtime needs from the file's metadata.json (written by sng/training/export.py).
struct ModelMetadata {
  int format_version = 0;
  std::string name;
  ImageSpec image;            // preprocessing of the front camera
  int path_num_points = 0;    // [-] N of the navigation path input
  double path_spacing_m = 0;  // [m] arc-length spacing of the path points
  int num_poses = 8;          // [-] output poses, 0.5 s apart
  // the model reads the narrow front camera (input image_front_narrow after ego; metadata
  // input_spec lists it), preprocessed with `image` like the front camera
  bool reads_front_narrow = false;
  // the model reads the light channels (input "lights", float32 [B, 4], the last forward
  // argument; metadata input_spec lists it); light_params: metadata "lights" or the defaults
  bool reads_lights = false;
  features::LightFeatureParams light_params;
  std::string torch_version;  // torch that exported the file
  // The vehicle the model plans for (metadata "vehicle", sng.vehicle.EGO at export); absent in
  // files exported before the block existed.
  bool has_vehicle = false;
  double vehicle_length_m = 0.0;               // [m]
  double vehicle_width_m = 0.0;                // [m]
  double vehicle_rear_axle_to_center_m = 0.0;  // [m]
};

// Parses metadata.json text (its "path", "image_preprocessing" and "lights" blocks with the
// feature library's parsers); throws std::invalid_argument naming the missing or bad field.
ModelMetadata ParseModelMetadata(const std::string& json_text);

// "" when the model's vehicle (if it names one) has the ego box the node checks collisions with
// (within 1 mm), else a sentence naming both; the node warns with it at start.
std::string VehicleMismatch(const ModelMetadata& meta, double ego_length_m, double ego_width_m,
                            double ego_rear_axle_to_center_m);

// The feature builder's configuration for this model: its path input, image preprocessing and
// light input, the SNG core's defaults otherwise, no path noise.
inline features::FeatureConfig FeatureConfigOf(const ModelMetadata& meta) {
  features::FeatureConfig config;
  config.sng.num_points = meta.path_num_points;
  config.sng.spacing_m = meta.path_spacing_m;
  config.image = meta.image;
  config.lights = meta.reads_lights;
  config.light_params = meta.light_params;
  return config;
}

// One planning query, batch of one: the feature library's tensors (features/model_inputs.h),
// built by features::FeatureBuilder.
using ModelInputs = features::ModelInputs;

// [num_poses] x (x [m], y [m], yaw [rad]) in the ego frame at t = 0.5, 1.0, ... s.
using ModelPlan = std::vector<std::array<double, 3>>;

class TrajectoryModel {
 public:
  virtual ~TrajectoryModel() = default;
  virtual const ModelMetadata& metadata() const = 0;
  virtual const TokenEncoder& encoder() const = 0;
  // Throws std::runtime_error when inference fails.
  virtual ModelPlan Predict(const ModelInputs& inputs) = 0;
};

// Loads a TorchScript file with metadata.json and token_table.json extra files and checks the
// forward signature with one trial forward. Throws std::runtime_error whose message names what
// was expected (file, extra file, argument names, output shape). With `optimize` the module is
// frozen and passed through torch.jit.optimize_for_inference (weights folded into the graph,
// conv/linear pre-packed); outputs then differ from the unoptimised module by float rounding
// only (the parity tests hold both to 1e-4).
std::unique_ptr<TrajectoryModel> LoadTorchScriptModel(const std::string& path, int num_threads,
                                                      bool optimize = true);

}  // namespace runtime
}  // namespace sng
