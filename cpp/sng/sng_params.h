#pragma once

// Every tunable of the SNG core in one place, with units; Validate() range-checks them.

namespace sng {

// Training noise on the navigation path (README "Training noise"). Each draw is a Gaussian
// clipped to +/- clip_sigmas standard deviations. Off by default: the runtime never adds noise.
struct PathNoise {
  bool enabled = false;
  double longitudinal_sigma_m = 2.0;  // [m] shift of the sampling start along the route
  double lateral_sigma_m = 1.0;       // [m] shift of the whole path along ego y
  double heading_sigma_rad = 0.05;    // [rad] rotation of the whole path about the ego origin
  double jitter_sigma_m = 0.3;        // [m] independent x and y jitter of each point
  double clip_sigmas = 3.0;           // [-] each draw is clipped to +/- clip_sigmas * sigma
};

struct SngParams {
  int num_points = 4;                     // [-] navigation path points (paper's best: 4 x 10 m)
  double spacing_m = 10.0;                // [m] arc-length spacing of the path points
  double off_route_threshold_m = 5.0;     // [m] distance to the route beyond which off_route
  double speed_floor_mps = 1.0;           // [m/s] speed floor for the time to the maneuver
  double search_back_m = 10.0;            // [m] hinted localisation window behind the hint
  double search_ahead_m = 50.0;           // [m] hinted localisation window ahead of the hint
  double heading_weight_m_per_rad = 1.0;  // [m/rad] heading term of the localisation cost
  PathNoise noise;                        // training noise, off by default

  // Throws std::invalid_argument naming the field ("params.spacing_m: -1 must be ...").
  void Validate() const;
};

inline constexpr int kMaxPathPoints = 1000;  // [-] upper bound on num_points

}  // namespace sng
