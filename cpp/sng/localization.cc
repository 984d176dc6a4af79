#include "sng/localization.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sng/check.h"

namespace sng {

namespace {

struct Candidate {
  int segment = -1;
  double t = 0.0;         // [m] along the segment
  double distance = 0.0;  // [m]
  double cost = std::numeric_limits<double>::infinity();
};

// A candidate must be cheaper by this much to replace the best: near-ties (a route passing over
// itself) go to the smaller s [m].
constexpr double kTieToleranceM = 1e-6;

// Best segment in [first, last] by the localisation cost.
Candidate Search(const Route& route, const Eigen::Vector2d& e, double yaw, double weight,
                 int first, int last, Candidate best) {
  const auto& points = route.points();
  for (int i = first; i <= last; ++i) {
    const Eigen::Vector2d& a = points[i];
    const Eigen::Vector2d& d = route.segment_direction(i);
    const Eigen::Vector2d v = e - a;
    const double t = std::clamp(v.dot(d), 0.0, route.segment_length(i));
    const double dist2 = (v - t * d).squaredNorm();
    // cost >= distance: skip without the square root and the angle when it cannot win.
    const double to_beat = best.cost - kTieToleranceM;
    if (to_beat <= 0.0 || dist2 >= to_beat * to_beat) continue;
    const double dist = std::sqrt(dist2);
    const double cost = dist + weight * std::abs(WrapAngle(yaw - route.segment_yaw(i)));
    if (cost < to_beat) best = Candidate{i, t, dist, cost};
  }
  return best;
}

}  // namespace

Localization Localize(const Route& route, const Pose2& ego, std::optional<double> s_hint,
                      const SngParams& params) {
  CheckPose(ego, "ego");
  params.Validate();
  const Eigen::Vector2d e(ego.x, ego.y);
  const double w = params.heading_weight_m_per_rad;
  const int last_segment = route.num_segments() - 1;
  Candidate best;
  if (s_hint.has_value()) {
    CheckFinite(*s_hint, "s_hint");
    const double hint = std::clamp(*s_hint, 0.0, route.length());
    const int first = route.SegmentAt(hint - params.search_back_m);
    const int last = route.SegmentAt(hint + params.search_ahead_m);
    best = Search(route, e, ego.yaw, w, first, last, Candidate{});
    if (best.distance > params.off_route_threshold_m) {
      best = Search(route, e, ego.yaw, w, 0, last_segment, best);
    }
  } else {
    best = Search(route, e, ego.yaw, w, 0, last_segment, Candidate{});
  }
  const int i = best.segment;
  const Eigen::Vector2d& d = route.segment_direction(i);
  const Eigen::Vector2d foot = route.points()[i] + best.t * d;
  const Eigen::Vector2d r = e - foot;
  const double cross = d.x() * r.y() - d.y() * r.x();
  Localization out;
  out.s = std::min(route.cumulative_s()[i] + best.t, route.length());
  out.lateral_offset = cross < 0.0 ? -best.distance : best.distance;
  out.heading_error = WrapAngle(ego.yaw - route.segment_yaw(i));
  out.off_route = best.distance > params.off_route_threshold_m;
  return out;
}

}  // namespace sng
