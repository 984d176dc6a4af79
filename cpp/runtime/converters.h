// LCM message <-> planner struct converters. Inbound converters validate and throw
// std::invalid_argument naming the field and the value: every number finite and within the
// limits of PlannerParams (max_abs_coordinate_m, max_abs_speed_mps, ... with the key in the
// message), counts equal to the array sizes and within max_route_points etc., a JPEG / PNG
// header that agrees with the declared size and stays within max_image_pixels. Outbound ones
// cannot fail; their input is finite (planner.h: Plan's outputs are).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "runtime/planner.h"
#include "runtime/planner_params.h"
#include "runtime/planner_types.h"
#include "sng/ego_state_t.hpp"
#include "sng/image_t.hpp"
#include "sng/object_list_t.hpp"
#include "sng/planner_status_t.hpp"
#include "sng/route_lanes_t.hpp"
#include "sng/route_t.hpp"
#include "sng/sng_t.hpp"
#include "sng/traffic_light_list_t.hpp"
#include "sng/trajectory_t.hpp"

namespace sng {
namespace runtime {

EgoState EgoStateFromLcm(const ego_state_t& msg, const PlannerParams& limits = PlannerParams());
// Builds the sng::Route (its own checks apply: too few points, bad maneuvers ...).
RouteInput RouteFromLcm(const route_t& msg, const PlannerParams& limits = PlannerParams());
// The rvalue overload moves the pixel data instead of copying it.
RawImage ImageFromLcm(const image_t& msg, const PlannerParams& limits = PlannerParams());
RawImage ImageFromLcm(image_t&& msg, const PlannerParams& limits = PlannerParams());
ObjectList ObjectsFromLcm(const object_list_t& msg, const PlannerParams& limits = PlannerParams());
// Every light's state one of traffic_light_t.STATE_*, its position within
// max_abs_coordinate_m, yaw finite, width in (0, max_object_size_m].
TrafficLightList TrafficLightsFromLcm(const traffic_light_list_t& msg,
                                      const PlannerParams& limits = PlannerParams());
// Every array num_pieces long (within max_route_lanes); each piece 0 <= s0 < s1, both within
// max_abs_coordinate_m, pieces ordered and not overlapping, left_offset_m >= 0,
// right_offset_m <= 0, both within max_object_size_m.
RouteLanes RouteLanesFromLcm(const route_lanes_t& msg,
                             const PlannerParams& limits = PlannerParams());

// Width and height in the header of a JPEG (SOF segment) or PNG (IHDR chunk) file, read without
// decoding it; throws std::invalid_argument when the header is missing or cut short.
std::pair<int, int> CompressedImageSize(ImageEncoding encoding, const std::vector<uint8_t>& data);

trajectory_t TrajectoryToLcm(const PlannerOutput& out);
sng_t SngToLcm(const PlannerOutput& out);

// Counters the node keeps across cycles, for planner_status_t.
struct PlannerCounters {
  int64_t cycle = 0;
  int64_t num_invalid = 0;
  int64_t num_fallback = 0;
};
planner_status_t StatusToLcm(const PlannerOutput& out, const PlannerCounters& counters,
                             int64_t end_utime, double cycle_ms);

}  // namespace runtime
}  // namespace sng
