// The model's plan, smoothed: a least-squares polynomial in time through the plan's poses that
// starts where the ego is, at the ego's velocity. One definition for the node (runtime planner,
// before its checks) and the evaluation's model planner (sng.eval.model_planner).
//
//   PlanSmoothing s = SmoothPlan(plan, times, vx, vy, params);
//   // s.poses: the smoothed plan, or the model's own when s.smoothed is false (s.why_not)
//
// Per ego-frame axis, x(t) = vx t + c2 t^2 + ... + c_d t^d (x(0) = 0, x'(0) = vx; the same for
// y with vy), fitted to the plan's positions at its times; the heading of a pose is the fitted
// velocity's direction where the fitted speed is at least params.min_heading_speed_mps, else the
// model's own. A learned planner's poses carry frame-to-frame jitter in position and heading
// that a controller turns into yaw acceleration and jerk (NAVSIM's comfort bounds, docs/
// definitions.md section 4, count it); the fit removes it without moving the plan by more than
// params.max_deviation_m at any pose. The model's plan is kept as it is (smoothed = false) when
// the fit would move a pose farther than that (or than params.max_relative_deviation of the
// plan's path length), would step against the plan's direction (a
// polynomial through a stop overshoots and comes back), or the plan has fewer poses than the fit
// has coefficients plus two.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace sng {
namespace features {

struct PlanSmoothingParams {
  int degree = 4;                // [-] polynomial degree d, [2, 6]
  double max_deviation_m = 0.5;  // [m] largest move of a pose by the fit, (0, 10]
  // [-] ... and at most this share of the plan's path length (a creeping plan of 1 m is moved
  // by 5 cm at most: near a car ahead the fit must not carry the ego further), (0, 1]
  double max_relative_deviation = 0.05;
  double min_heading_speed_mps = 1.0;  // [m/s] below: the model's heading is kept, [0, 10]
};

// Throws std::invalid_argument naming the field when a value is out of its range.
void CheckPlanSmoothingParams(const PlanSmoothingParams& params);

struct PlanSmoothing {
  std::vector<std::array<double, 3>> poses;  // ego frame x [m], y [m], yaw [rad] per pose
  bool smoothed = false;                     // false: poses are the model's own
  double max_deviation_m = 0;                // [m] largest move of a pose by the fit
  std::string why_not;                       // empty when smoothed
};

// plan: the model's poses (ego frame x, y, yaw) at times [s] (increasing, > 0); vx, vy [m/s]:
// the ego's velocity in its own frame. Throws std::invalid_argument when plan and times differ
// in length, a time is not finite / positive / increasing, a value is not finite, or params are
// out of range.
PlanSmoothing SmoothPlan(const std::vector<std::array<double, 3>>& plan,
                         const std::vector<double>& times, double vx, double vy,
                         const PlanSmoothingParams& params = {});

}  // namespace features
}  // namespace sng
