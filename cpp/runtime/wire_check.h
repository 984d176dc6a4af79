// Checks an encoded LCM message of one of the planner's input types before lcm-gen's decoder
// sees it. The generated decode trusts every declared count: it resizes vectors to a negative or
// huge count (std::length_error / bad_alloc, or gigabytes and seconds of work) before it checks
// that the bytes are there. These checks walk the LCM wire format instead (8-byte fingerprint,
// then the fields in order, big-endian; int32 counts and string lengths before their data;
// nested structs without a fingerprint) and allocate nothing:
//   - the fingerprint is the type's (another project type is named: "this is sng.image_t"),
//   - every count is >= 0, within its limit (PlannerParams max_route_points, ...), and the bytes
//     it declares are present,
//   - the message ends exactly where its fields end (no trailing bytes: a count that is smaller
//     than its array would otherwise shift every later field),
//   - strings have a length >= 1 that ends in the NUL byte the encoder writes.
// Element types are fixed-size (maneuver_t 11 bytes, object_t 73 bytes, traffic_light_t 41
// bytes), so each check is O(1).
// The wire layouts below follow lcm_types/*.lcm; the fingerprint comparison fails for every
// message if a .lcm file changes without this file, and test/wire_check_test.cc encodes each
// type with the generated encoder and checks that the walk ends exactly at the encoded size.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "runtime/planner_params.h"

namespace sng {
namespace runtime {

// Each returns an empty string when `data` holds one well-formed message of the type within
// `limits`, else one line naming the field and the value ("route_t.num_maneuvers: 100000000
// exceeds max_route_maneuvers 10000", "fingerprint 0x... is not sng.route_t's (0x...): this is
// sng.image_t").
std::string CheckEgoStateWire(const void* data, size_t size);
std::string CheckRouteWire(const void* data, size_t size, const PlannerParams& limits);
std::string CheckImageWire(const void* data, size_t size, const PlannerParams& limits);
std::string CheckObjectListWire(const void* data, size_t size, const PlannerParams& limits);
std::string CheckTrafficLightListWire(const void* data, size_t size, const PlannerParams& limits);
std::string CheckRouteLanesWire(const void* data, size_t size, const PlannerParams& limits);

// utime and route_id of a route_t that passed CheckRouteWire (fixed offsets after the
// fingerprint): what the node compares to skip a route it already holds, without decoding it.
struct RouteIds {
  int64_t utime = 0;
  int64_t route_id = 0;
};
RouteIds PeekRouteIds(const void* data);

}  // namespace runtime
}  // namespace sng
