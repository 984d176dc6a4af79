// The exported trajectory model behind one small interface. Only torch_model.cc includes torch
// headers (a torch translation unit takes ~30 s to compile); everything else sees this file.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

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
  std::string torch_version;  // torch that exported the file
};

// Parses metadata.json text; throws std::invalid_argument naming the missing or bad field.
ModelMetadata ParseModelMetadata(const std::string& json_text);

// One planning query, batch of one. Layouts follow the exported forward():
// forward(tbt_ids int64[B,L], tbt_mask bool[B,L], path float32[B,N,2], path_mask float32[B,N],
//         command int64[B], image float32[B,3,H,W], ego float32[B,4]) -> float32[B,8,3].
struct ModelInputs {
  std::vector<int64_t> tbt_ids;   // [L]
  std::vector<uint8_t> tbt_mask;  // [L] 1 = token
  std::vector<float> path;        // [N*2] ego frame x, y interleaved
  std::vector<float> path_mask;   // [N] 1 = real route point
  int64_t command = 3;            // sng_t.COMMAND_*
  std::vector<float> image;       // [3*H*W] preprocessed CHW
  std::array<float, 4> ego{};     // vx, vy [m/s], ax, ay [m/s^2], ego frame
};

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
