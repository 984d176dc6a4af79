// The traffic-light input of a model: the state of the nearest light ahead on the route, as an
// object-level input (a car's traffic-light recognition, or V2X, delivers it; the front camera
// shows a light only a few pixels across). PlanT (Renz et al. 2022, "PlanT: Explainable Planning
// Transformers via Object-Level Representations") feeds the light state to a learned planner the
// same way. One definition for training, evaluation and the runtime (README "Light channels").
//
//   channels = LightChannels(route, sng.localization.s, lights, params);
//   // [red, yellow, green, ahead_m / range_m]; no light ahead: [0, 0, 0, 1]
//
// Only the stop line's centre and the state are used: the light's yaw and stop-line width are
// not (the training data records x, y and state only), so a light of a crossing road whose stop
// line centre lies within lateral_m of the route counts too.
#pragma once

#include <array>
#include <vector>

#include "sng/route.h"
#include "vehicle/vehicle.h"

namespace sng {
namespace features {

inline constexpr int kLightChannels = 4;  // [-] red, yellow, green, ahead_m / range_m

// The values of lcm traffic_light_t's STATE_* constants (and runtime::LightState's).
enum class LightColor : int { kUnknown = 0, kRed = 1, kYellow = 2, kGreen = 3 };

// One light: the world-frame centre of the stop line it controls, and the colour it shows.
struct LightObservation {
  double x = 0, y = 0;  // [m] world frame
  LightColor color = LightColor::kUnknown;
};

struct LightFeatureParams {
  double range_m = 80.0;   // [m] farthest stop line ahead of the nose that counts, (0, 1000]
  double lateral_m = 2.0;  // [m] largest |lateral offset| of the stop-line centre, (0, 20]
  // [m] rear axle -> front bumper of the ego (the nose), [0, 20]: distances are from the nose
  double nose_offset_m =
      vehicle::kEgoVehicle.rear_axle_to_center_m() + 0.5 * vehicle::kEgoVehicle.length_m;

  // Throws std::invalid_argument naming the field ("light_params.range_m: 0 is not in ...").
  void Validate() const;
};

// The light channels at the ego's arc length `s_ego` [m] (the rear axle's, Localize's s) on
// `route`: of the lights with colour red, yellow or green and finite x, y (unknown and
// non-finite ones are skipped), the one whose stop-line centre projects onto the route
// centerline at arc length s_l with 0 < ahead_m = s_l - (s_ego + nose_offset_m) <= range_m and
// |lateral offset| <= lateral_m, the nearest ahead (smallest ahead_m; ties to the first listed).
// The projection is the SNG core's (Localize, no heading term) over the route between the nose
// and range_m past it, so a light beside another pass of a looping route does not count; a
// projection clamped to the route's first or last point (the light lies before its start or
// past its end) does not count either. Output [red, yellow, green] one-hot of its colour and
// ahead_m / range_m in (0, 1]; none: [0, 0, 0, 1]. Always finite. Throws std::invalid_argument on
// invalid params or a non-finite s_ego.
std::array<float, kLightChannels> LightChannels(const Route& route, double s_ego,
                                                const std::vector<LightObservation>& lights,
                                                const LightFeatureParams& params);

// [0, 0, 0, 1]: no light ahead (no light information, or none that applies).
std::array<float, kLightChannels> NoLightChannels();

}  // namespace features
}  // namespace sng
