// LCM message <-> planner struct converters. Inbound converters validate and throw
// std::invalid_argument naming the field and the value; outbound ones cannot fail.
#pragma once

#include <cstdint>

#include "runtime/planner.h"
#include "runtime/planner_types.h"
#include "sng/ego_state_t.hpp"
#include "sng/image_t.hpp"
#include "sng/object_list_t.hpp"
#include "sng/planner_status_t.hpp"
#include "sng/route_t.hpp"
#include "sng/sng_t.hpp"
#include "sng/trajectory_t.hpp"

namespace sng {
namespace runtime {

EgoState EgoStateFromLcm(const ego_state_t& msg);
// Builds the sng::Route (its own checks apply: too few points, bad maneuvers ...).
RouteInput RouteFromLcm(const route_t& msg);
RawImage ImageFromLcm(const image_t& msg);
ObjectList ObjectsFromLcm(const object_list_t& msg);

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
