#include "sng/path_noise.h"

#include <algorithm>
#include <cmath>

#include "sng/check.h"

namespace sng {

uint64_t NoiseRng::NextU64() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double NoiseRng::NextUniform() {
  // 53 random bits, shifted by half a step so the result is never 0 or 1.
  return (static_cast<double>(NextU64() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double NoiseRng::NextGaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double radius = std::sqrt(-2.0 * std::log(NextUniform()));
  const double angle = 2.0 * M_PI * NextUniform();
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

double NoiseRng::Clipped(double sigma, double clip_sigmas) {
  const double g = std::clamp(NextGaussian(), -clip_sigmas, clip_sigmas);
  return sigma * g;
}

NavigationPath ComputeNoisyNavigationPath(const Route& route, const Pose2& ego, double s,
                                          int num_points, double spacing_m, const PathNoise& noise,
                                          uint64_t noise_seed) {
  CheckNonNegative(noise.longitudinal_sigma_m, "noise.longitudinal_sigma_m");
  CheckNonNegative(noise.lateral_sigma_m, "noise.lateral_sigma_m");
  CheckNonNegative(noise.heading_sigma_rad, "noise.heading_sigma_rad");
  CheckNonNegative(noise.jitter_sigma_m, "noise.jitter_sigma_m");
  CheckPositive(noise.clip_sigmas, "noise.clip_sigmas");
  CheckFinite(s, "s");
  NoiseRng rng(noise_seed);
  const double clip = noise.clip_sigmas;
  const double ds = rng.Clipped(noise.longitudinal_sigma_m, clip);
  const double dy = rng.Clipped(noise.lateral_sigma_m, clip);
  const double dyaw = rng.Clipped(noise.heading_sigma_rad, clip);
  const double start = std::clamp(s + ds, 0.0, route.length());
  NavigationPath path = ComputeNavigationPath(route, ego, start, num_points, spacing_m);
  const Eigen::Rotation2Dd rotation(dyaw);
  for (Eigen::Vector2d& p : path.points) {
    p = rotation * p;
    p.y() += dy;
    const double jx = rng.Clipped(noise.jitter_sigma_m, clip);
    const double jy = rng.Clipped(noise.jitter_sigma_m, clip);
    p += Eigen::Vector2d(jx, jy);
  }
  return path;
}

}  // namespace sng
