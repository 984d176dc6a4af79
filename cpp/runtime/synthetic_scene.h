// A fixed, self-contained driving scene as LCM messages, for --benchmark and the C++ tests:
// a route straight east for 150 m then a left turn onto a road north, the ego 10 m/s on it, a
// JPEG front image and a few vehicles beside the road.
#pragma once

#include <cstdint>

#include "sng/ego_state_t.hpp"
#include "sng/image_t.hpp"
#include "sng/object_list_t.hpp"
#include "sng/route_t.hpp"

namespace sng {
namespace runtime {

struct SyntheticScene {
  ego_state_t ego_state;
  route_t route;
  image_t image;
  object_list_t objects;
};

// `image_width` x `image_height` JPEG (default: the world's front camera, sng/world/camera.py);
// `num_objects` vehicles parked 6 m beside the road.
SyntheticScene MakeSyntheticScene(int64_t utime, int image_width = 512, int image_height = 256,
                                  int num_objects = 8);

}  // namespace runtime
}  // namespace sng
