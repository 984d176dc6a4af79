#pragma once

// A planar pose and its conversion to an Eigen isometry (frame change world <- ego).

#include <cmath>
#include <string_view>

#include <Eigen/Geometry>

namespace sng {

// World-frame pose of the ego rear axle: x east [m], y north [m], yaw counter-clockwise from +x
// [rad]. The ego frame has x forward, y left.
struct Pose2 {
  double x = 0.0;    // [m]
  double y = 0.0;    // [m]
  double yaw = 0.0;  // [rad]
};

// T_world_ego: maps ego-frame points to the world frame.
inline Eigen::Isometry2d WorldFromEgo(const Pose2& ego) {
  Eigen::Isometry2d t = Eigen::Isometry2d::Identity();
  t.translate(Eigen::Vector2d(ego.x, ego.y));
  t.rotate(Eigen::Rotation2Dd(ego.yaw));
  return t;
}

// Wraps an angle to [-pi, pi).
inline double WrapAngle(double angle) {
  constexpr double kTwoPi = 2.0 * M_PI;
  const double wrapped = angle - kTwoPi * std::floor((angle + M_PI) / kTwoPi);
  return wrapped >= M_PI ? wrapped - kTwoPi : wrapped;
}

// Throws std::invalid_argument unless x, y and yaw are finite ("<field>.x" ...).
void CheckPose(const Pose2& pose, std::string_view field);

}  // namespace sng
