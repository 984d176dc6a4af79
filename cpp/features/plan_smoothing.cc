#include "features/plan_smoothing.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace sng {
namespace features {
namespace {

// [m] a step shorter than this has no direction; a fitted step this far backwards is one
constexpr double kMinStepM = 0.01;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void CheckPlanSmoothingParams(const PlanSmoothingParams& p) {
  if (p.degree < 2 || p.degree > 6) {
    throw std::invalid_argument("plan smoothing: degree " + std::to_string(p.degree) +
                                " is outside [2, 6]");
  }
  if (!(p.max_deviation_m > 0 && p.max_deviation_m <= 10)) {
    throw std::invalid_argument("plan smoothing: max_deviation_m " + Num(p.max_deviation_m) +
                                " is outside (0, 10]");
  }
  if (!(p.max_relative_deviation > 0 && p.max_relative_deviation <= 1)) {
    throw std::invalid_argument("plan smoothing: max_relative_deviation " +
                                Num(p.max_relative_deviation) + " is outside (0, 1]");
  }
  if (!(p.min_heading_speed_mps >= 0 && p.min_heading_speed_mps <= 10)) {
    throw std::invalid_argument("plan smoothing: min_heading_speed_mps " +
                                Num(p.min_heading_speed_mps) + " is outside [0, 10]");
  }
}

PlanSmoothing SmoothPlan(const std::vector<std::array<double, 3>>& plan,
                         const std::vector<double>& times, double vx, double vy,
                         const PlanSmoothingParams& params) {
  CheckPlanSmoothingParams(params);
  if (plan.size() != times.size()) {
    throw std::invalid_argument("plan smoothing: " + std::to_string(plan.size()) + " poses but " +
                                std::to_string(times.size()) + " times");
  }
  if (!std::isfinite(vx) || !std::isfinite(vy)) {
    throw std::invalid_argument("plan smoothing: ego velocity (" + Num(vx) + ", " + Num(vy) +
                                ") is not finite");
  }
  const int n = static_cast<int>(plan.size());
  for (int k = 0; k < n; ++k) {
    const double t = times[static_cast<size_t>(k)];
    const double prev = k ? times[static_cast<size_t>(k - 1)] : 0.0;
    if (!std::isfinite(t) || !(t > prev)) {
      throw std::invalid_argument("plan smoothing: times[" + std::to_string(k) + "] " + Num(t) +
                                  " is not a finite time after " + Num(prev));
    }
    for (int j = 0; j < 3; ++j) {
      if (!std::isfinite(plan[static_cast<size_t>(k)][static_cast<size_t>(j)])) {
        throw std::invalid_argument("plan smoothing: pose " + std::to_string(k) + " value " +
                                    std::to_string(j) + " is not finite");
      }
    }
  }
  PlanSmoothing out;
  out.poses = plan;
  const int m = params.degree - 1;  // free coefficients c2..c_d
  if (n < m + 2) {
    out.why_not =
        "plan has " + std::to_string(n) + " poses, the fit needs at least " + std::to_string(m + 2);
    return out;
  }
  Eigen::MatrixXd a(n, m);   // t^2 .. t^d
  Eigen::MatrixXd da(n, m);  // their derivatives
  Eigen::VectorXd t(n);
  for (int k = 0; k < n; ++k) {
    t(k) = times[static_cast<size_t>(k)];
    for (int i = 0; i < m; ++i) {
      const int p = i + 2;
      a(k, i) = std::pow(t(k), p);
      da(k, i) = p * std::pow(t(k), p - 1);
    }
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::VectorXd pos[2], vel[2];
  const double v0[2] = {vx, vy};
  for (int axis = 0; axis < 2; ++axis) {
    Eigen::VectorXd b(n);
    for (int k = 0; k < n; ++k) b(k) = plan[static_cast<size_t>(k)][static_cast<size_t>(axis)];
    const Eigen::VectorXd c = qr.solve(b - v0[axis] * t);
    pos[axis] = v0[axis] * t + a * c;
    vel[axis] = Eigen::VectorXd::Constant(n, v0[axis]) + da * c;
  }
  // The plan's direction of travel so far: the ego's velocity, then each raw step that moves.
  double dir[2] = {vx, vy};
  double prev_raw[2] = {0, 0}, prev_fit[2] = {0, 0};
  for (int k = 0; k < n; ++k) {
    const auto& raw = plan[static_cast<size_t>(k)];
    out.max_deviation_m =
        std::max(out.max_deviation_m, std::hypot(pos[0](k) - raw[0], pos[1](k) - raw[1]));
    const double raw_step[2] = {raw[0] - prev_raw[0], raw[1] - prev_raw[1]};
    if (std::hypot(raw_step[0], raw_step[1]) > kMinStepM)
      dir[0] = raw_step[0], dir[1] = raw_step[1];
    const double norm = std::hypot(dir[0], dir[1]);
    const double along =
        norm > 0 ? ((pos[0](k) - prev_fit[0]) * dir[0] + (pos[1](k) - prev_fit[1]) * dir[1]) / norm
                 : 0.0;
    if (along < -kMinStepM && out.why_not.empty()) {
      out.why_not = "the fit steps against the plan's direction at pose " + std::to_string(k);
    }
    prev_raw[0] = raw[0], prev_raw[1] = raw[1];
    prev_fit[0] = pos[0](k), prev_fit[1] = pos[1](k);
  }
  // the raw plan's path length, origin to the last pose
  double length_m = 0, last[2] = {0, 0};
  for (const auto& raw : plan) {
    length_m += std::hypot(raw[0] - last[0], raw[1] - last[1]);
    last[0] = raw[0], last[1] = raw[1];
  }
  const double allowed_m =
      std::min(params.max_deviation_m, params.max_relative_deviation * length_m);
  if (out.why_not.empty() && !(out.max_deviation_m <= allowed_m + 1e-9)) {
    out.why_not = "the fit moves a pose " + Num(out.max_deviation_m) + " m (at most " +
                  Num(allowed_m) + " m: max_deviation_m " + Num(params.max_deviation_m) +
                  ", max_relative_deviation " + Num(params.max_relative_deviation) + " of " +
                  Num(length_m) + " m)";
  }
  if (!out.why_not.empty()) {
    out.poses = plan;
    return out;
  }
  for (int k = 0; k < n; ++k) {
    auto& q = out.poses[static_cast<size_t>(k)];
    q[0] = pos[0](k);
    q[1] = pos[1](k);
    const double speed = std::hypot(vel[0](k), vel[1](k));
    if (speed >= params.min_heading_speed_mps && speed > 0) q[2] = std::atan2(vel[1](k), vel[0](k));
  }
  out.smoothed = true;
  return out;
}

}  // namespace features
}  // namespace sng
