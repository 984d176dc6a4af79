#pragma once

// Seeded, deterministic training noise on the navigation path (README "Training noise").

#include <cstdint>

#include "sng/navigation_path.h"
#include "sng/pose2.h"
#include "sng/route.h"
#include "sng/sng_params.h"

namespace sng {

// A small portable generator (SplitMix64) with Box-Muller normals, so one seed gives the same
// noise with any compiler and standard library (std::normal_distribution does not).
class NoiseRng {
 public:
  explicit NoiseRng(uint64_t seed) : state_(seed) {}
  uint64_t NextU64();
  double NextUniform();   // in (0, 1)
  double NextGaussian();  // standard normal; Box-Muller pairs, the second kept for the next call
  // sigma * N(0, 1), clipped to +/- clip_sigmas * sigma.
  double Clipped(double sigma, double clip_sigmas);

 private:
  uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// The navigation path with noise, drawn in this order from NoiseRng(noise_seed):
// longitudinal shift ds, lateral shift dy, heading rotation dyaw, then (jx, jy) per point.
// The route is sampled from s + ds (clamped to [0, length]; the mask follows that sampling), the
// points are moved to the ego frame, rotated by dyaw about the ego origin, shifted by dy along
// ego y, and jittered. noise.enabled is ignored here (the caller chose to add noise).
// Throws like ComputeNavigationPath and on bad noise magnitudes.
NavigationPath ComputeNoisyNavigationPath(const Route& route, const Pose2& ego, double s,
                                          int num_points, double spacing_m, const PathNoise& noise,
                                          uint64_t noise_seed);

}  // namespace sng
