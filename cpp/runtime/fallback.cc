#include "runtime/fallback.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sng {
namespace runtime {

namespace {
double WrapAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0) a += 2.0 * M_PI;
  return a - M_PI;
}
}  // namespace

double BrakingDistance(double v0_mps, double decel_mps2, double t_s) {
  const double v0 = std::max(0.0, v0_mps);
  const double t_stop = v0 / decel_mps2;
  const double t = std::clamp(t_s, 0.0, t_stop);
  return v0 * t - 0.5 * decel_mps2 * t * t;
}

std::vector<TimedPose> BrakeAlongPath(const std::vector<TimedPose>& path, double v0_mps,
                                      double decel_mps2, const std::vector<double>& times) {
  if (!std::isfinite(v0_mps)) {
    throw std::invalid_argument("fallback: v0_mps must be finite, got " + std::to_string(v0_mps));
  }
  if (!(decel_mps2 > 0.0) || !std::isfinite(decel_mps2)) {
    throw std::invalid_argument("fallback: decel_mps2 must be > 0, got " +
                                std::to_string(decel_mps2));
  }
  std::vector<double> distances;
  distances.reserve(times.size());
  for (double t : times) {
    if (!std::isfinite(t)) throw std::invalid_argument("fallback: time is not finite");
    distances.push_back(BrakingDistance(v0_mps, decel_mps2, t));
  }
  return PosesAlongPath(path, distances, times);
}

std::vector<TimedPose> PosesAlongPath(const std::vector<TimedPose>& path,
                                      const std::vector<double>& distances_m,
                                      const std::vector<double>& times) {
  if (distances_m.size() != times.size()) {
    throw std::invalid_argument("fallback: " + std::to_string(distances_m.size()) +
                                " distances for " + std::to_string(times.size()) + " times");
  }
  // Polyline with cumulative arc length, starting at the ego origin.
  std::vector<TimedPose> pts;
  pts.reserve(path.size() + 1);
  pts.push_back(TimedPose{});
  for (const TimedPose& p : path) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.yaw)) {
      throw std::invalid_argument("fallback: path pose is not finite");
    }
    pts.push_back(p);
  }
  std::vector<double> cum(pts.size(), 0.0);
  for (size_t i = 1; i < pts.size(); ++i) {
    cum[i] = cum[i - 1] + std::hypot(pts[i].x - pts[i - 1].x, pts[i].y - pts[i - 1].y);
  }
  std::vector<TimedPose> out;
  out.reserve(times.size());
  for (size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    const double d = distances_m[k];
    if (!std::isfinite(t)) throw std::invalid_argument("fallback: time is not finite");
    if (!std::isfinite(d) || d < 0) {
      throw std::invalid_argument("fallback: distance must be finite and >= 0, got " +
                                  std::to_string(d));
    }
    TimedPose q;
    q.t = t;
    if (d >= cum.back()) {
      // Past the end: straight along the last heading (the last segment's direction when it has
      // length, else the last pose's yaw).
      const TimedPose& last = pts.back();
      double heading = last.yaw;
      const size_t n = pts.size();
      if (n >= 2 && cum[n - 1] - cum[n - 2] > 1e-9) {
        heading = std::atan2(last.y - pts[n - 2].y, last.x - pts[n - 2].x);
      }
      const double extra = d - cum.back();
      q.x = last.x + extra * std::cos(heading);
      q.y = last.y + extra * std::sin(heading);
      q.yaw = last.yaw;
    } else {
      const size_t i = static_cast<size_t>(std::upper_bound(cum.begin(), cum.end(), d) -
                                           cum.begin());  // cum[i-1] <= d < cum[i]
      const double seg = cum[i] - cum[i - 1];
      const double f = seg > 0 ? (d - cum[i - 1]) / seg : 0.0;
      q.x = pts[i - 1].x + f * (pts[i].x - pts[i - 1].x);
      q.y = pts[i - 1].y + f * (pts[i].y - pts[i - 1].y);
      q.yaw = WrapAngle(pts[i - 1].yaw + f * WrapAngle(pts[i].yaw - pts[i - 1].yaw));
    }
    out.push_back(q);
  }
  return out;
}

}  // namespace runtime
}  // namespace sng
