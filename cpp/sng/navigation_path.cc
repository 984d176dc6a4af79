#include "sng/navigation_path.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "sng/check.h"
#include "sng/sng_params.h"

namespace sng {

void SampleRouteAhead(const Route& route, double s, int num_points, double spacing_m,
                      std::vector<Eigen::Vector2d>* world_points, std::vector<uint8_t>* mask) {
  const double length = route.length();
  const double start = std::clamp(s, 0.0, length);
  world_points->resize(num_points);
  mask->resize(num_points);
  for (int i = 0; i < num_points; ++i) {
    const double si = start + (i + 1) * spacing_m;
    const bool inside = si <= length + kPathEndToleranceM;
    (*mask)[i] = inside ? 1 : 0;
    (*world_points)[i] = inside ? route.PointAt(si) : route.points().back();
  }
}

NavigationPath ComputeNavigationPath(const Route& route, const Pose2& ego, double s, int num_points,
                                     double spacing_m) {
  CheckPose(ego, "ego");
  CheckFinite(s, "s");
  if (num_points < 1 || num_points > kMaxPathPoints) {
    throw std::invalid_argument("num_points: " + std::to_string(num_points) + " is not in [1, " +
                                std::to_string(kMaxPathPoints) + "]");
  }
  CheckPositive(spacing_m, "spacing_m");
  NavigationPath path;
  path.spacing_m = spacing_m;
  SampleRouteAhead(route, s, num_points, spacing_m, &path.points, &path.mask);
  const Eigen::Isometry2d ego_from_world = WorldFromEgo(ego).inverse();
  for (Eigen::Vector2d& p : path.points) p = ego_from_world * p;
  return path;
}

}  // namespace sng
