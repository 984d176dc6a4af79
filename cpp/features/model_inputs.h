// The tensors of one planning query, batch of one, in the layouts of the exported forward():
// forward(tbt_ids int64[B,L], tbt_mask bool[B,L], path float32[B,N,2], path_mask float32[B,N],
//         command int64[B], image float32[B,3,H,W], ego float32[B,4]
//         [, image_front_narrow float32[B,3,H,W]] [, lights float32[B,4]]) -> float32[B,8,3].
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace sng {
namespace features {

struct ModelInputs {
  std::vector<int64_t> tbt_ids;   // [L]
  std::vector<uint8_t> tbt_mask;  // [L] 1 = token
  std::vector<float> path;        // [N*2] ego frame x, y interleaved [m]
  std::vector<float> path_mask;   // [N] 1 = real route point
  int64_t command = 3;            // sng_t.COMMAND_*
  std::vector<float> image;       // [3*H*W] preprocessed CHW (empty when built without image)
  std::array<float, 4> ego{};     // vx, vy [m/s], ax, ay [m/s^2], ego frame
  // [3*H*W] the narrow front camera, preprocessed like `image`; empty unless the model reads it
  std::vector<float> image_front_narrow;
  std::vector<float> lights;  // [4] LightChannels; empty unless the model reads lights
};

}  // namespace features
}  // namespace sng
