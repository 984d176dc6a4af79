#include "runtime/ring_prediction.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "sng/tbt.h"

namespace sng {
namespace runtime {

std::optional<Ring> FitCircle(const std::vector<Eigen::Vector2d>& points, double* max_residual) {
  if (points.size() < 3) return std::nullopt;
  // About the first point, so that world coordinates of 1e5 m do not swamp the squares.
  const Eigen::Vector2d o = points.front();
  Eigen::MatrixXd a(static_cast<Eigen::Index>(points.size()), 3);
  Eigen::VectorXd b(static_cast<Eigen::Index>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d p = points[i] - o;
    const auto r = static_cast<Eigen::Index>(i);
    a(r, 0) = p.x();
    a(r, 1) = p.y();
    a(r, 2) = 1.0;
    b(r) = -p.squaredNorm();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < 3) return std::nullopt;  // collinear (or repeated) points: no circle
  const Eigen::Vector3d def = qr.solve(b);
  const Eigen::Vector2d c(-0.5 * def(0), -0.5 * def(1));
  const double r2 = c.squaredNorm() - def(2);
  if (!(r2 > 0.0) || !std::isfinite(r2)) return std::nullopt;
  Ring ring;
  ring.cx = o.x() + c.x();
  ring.cy = o.y() + c.y();
  ring.radius = std::sqrt(r2);
  if (max_residual != nullptr) {
    double worst = 0.0;
    for (const Eigen::Vector2d& p : points) {
      worst = std::max(worst, std::fabs((p - o - c).norm() - ring.radius));
    }
    *max_residual = worst;
  }
  return ring;
}

std::optional<Ring> RingAhead(const Route& route, double s_ego, double reach_m,
                              const PlannerParams& params) {
  const std::vector<Maneuver>& m = route.maneuvers();
  for (size_t i = 0; i < m.size(); ++i) {
    if (m[i].action != Action::kEnterRoundabout) continue;
    if (m[i].s > s_ego + reach_m) return std::nullopt;  // sorted by s: none nearer
    size_t j = i + 1;
    while (j < m.size() && !IsRoundaboutExit(m[j])) ++j;
    if (j == m.size()) return std::nullopt;  // the route ends on the ring: no exit to fit to
    const double s0 = m[i].s, s1 = m[j].s;
    if (s1 <= s_ego) continue;  // passed
    if (s1 - s0 < params.ring_min_arc_m) return std::nullopt;
    // The route on the ring, sampled every metre, without its ends: the maneuvers sit where
    // the junction's entry and exit lanes start, which curve onto and off the ring.
    const double trim = std::min(params.ring_end_trim_m, 0.25 * (s1 - s0));
    const double a = s0 + trim, b = s1 - trim;
    const int n = std::max(3, static_cast<int>(std::ceil(b - a)) + 1);
    std::vector<Eigen::Vector2d> pts;
    pts.reserve(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) pts.push_back(route.PointAt(a + (b - a) * k / (n - 1)));
    double residual = 0.0;
    std::optional<Ring> ring = FitCircle(pts, &residual);
    if (!ring || residual > params.ring_max_fit_residual_m ||
        ring->radius > params.ring_max_radius_m) {
      return std::nullopt;
    }
    ring->entry_s = s0;
    ring->exit_s = s1;
    return ring;
  }
  return std::nullopt;
}

bool Circulates(const ObjectState& o, const Ring& ring, const PlannerParams& params) {
  const double dx = o.x - ring.cx, dy = o.y - ring.cy;
  const double rho = std::hypot(dx, dy);
  const double speed = std::hypot(o.vx, o.vy);
  if (!(std::fabs(rho - ring.radius) <= params.ring_band_m) ||
      !(speed >= params.ring_min_speed_mps) || !(rho > 0.0)) {
    return false;
  }
  // |sin| of the angle between the velocity and the radial direction: 1 = along the tangent
  const double tangential = std::fabs(dx * o.vy - dy * o.vx) / (rho * speed);
  return tangential >= std::cos(params.ring_max_heading_rad);
}

std::vector<std::vector<collision::Box2>> PredictObjectBoxes(
    const ObjectList& objects, const std::vector<double>& t_after_list, const Ring* ring,
    const PlannerParams& params) {
  std::vector<std::vector<collision::Box2>> out(objects.objects.size());
  for (size_t i = 0; i < objects.objects.size(); ++i) {
    const ObjectState& o = objects.objects[i];
    out[i].reserve(t_after_list.size());
    if (ring != nullptr && Circulates(o, *ring, params)) {
      const double dx = o.x - ring->cx, dy = o.y - ring->cy;
      const double rho = std::hypot(dx, dy);
      const double theta0 = std::atan2(dy, dx);
      // signed angular speed: the tangential part of the velocity over the distance
      const double omega = (dx * o.vy - dy * o.vx) / (rho * rho);
      for (double t : t_after_list) {
        const double th = theta0 + omega * t;
        out[i].push_back(collision::Box2{ring->cx + rho * std::cos(th),
                                         ring->cy + rho * std::sin(th), o.yaw + omega * t, o.length,
                                         o.width});
      }
      continue;
    }
    for (double t : t_after_list) {
      out[i].push_back(collision::Box2{o.x + o.vx * t, o.y + o.vy * t, o.yaw, o.length, o.width});
    }
  }
  return out;
}

}  // namespace runtime
}  // namespace sng
