#include "sng/sng_params.h"

#include <stdexcept>
#include <string>

#include "sng/check.h"

namespace sng {

void SngParams::Validate() const {
  if (num_points < 1 || num_points > kMaxPathPoints) {
    throw std::invalid_argument("params.num_points: " + std::to_string(num_points) +
                                " is not in [1, " + std::to_string(kMaxPathPoints) + "]");
  }
  CheckPositive(spacing_m, "params.spacing_m");
  CheckPositive(off_route_threshold_m, "params.off_route_threshold_m");
  CheckPositive(speed_floor_mps, "params.speed_floor_mps");
  CheckNonNegative(search_back_m, "params.search_back_m");
  CheckNonNegative(search_ahead_m, "params.search_ahead_m");
  CheckNonNegative(heading_weight_m_per_rad, "params.heading_weight_m_per_rad");
  CheckNonNegative(noise.longitudinal_sigma_m, "params.noise.longitudinal_sigma_m");
  CheckNonNegative(noise.lateral_sigma_m, "params.noise.lateral_sigma_m");
  CheckNonNegative(noise.heading_sigma_rad, "params.noise.heading_sigma_rad");
  CheckNonNegative(noise.jitter_sigma_m, "params.noise.jitter_sigma_m");
  CheckPositive(noise.clip_sigmas, "params.noise.clip_sigmas");
}

}  // namespace sng
