#pragma once

// A navigation route: the world-frame lane-level centerline as a polyline with cumulative arc
// length, and the maneuvers along it at arc-length positions.

#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

#include <Eigen/Core>

#include "sng/maneuver.h"
#include "sng/segment_grid.h"

namespace sng {

class Route {
 public:
  // Consecutive points closer than this are merged (zero-length segments) [m].
  static constexpr double kMinSegmentLengthM = 1e-6;
  // Maneuvers may lie this far outside [0, length] (rounding in map code) and are clamped [m].
  static constexpr double kManeuverSlackM = 1e-3;

  // Throws std::invalid_argument naming the field and value when: a point is NaN/inf
  // ("points[i].x"), fewer than 2 distinct points remain ("points"), a maneuver has a non-finite
  // s, lies outside [0, length] by more than kManeuverSlackM, has action or hint kUnknown or out
  // of range, or an exit_number outside [0, kMaxRoundaboutExit], > 0 on an action other than
  // kEnterRoundabout except a roundabout exit (kNone with hint kTakeRoundaboutExit, see
  // IsRoundaboutExit in tbt.h), or 0 with hint kTakeRoundaboutExit ("maneuvers[k].<field>").
  // Maneuvers are stable-sorted by s (equal s keep their given order).
  Route(std::vector<Eigen::Vector2d> points, std::vector<Maneuver> maneuvers);

  // The polyline after merging zero-length segments; >= 2 points.
  const std::vector<Eigen::Vector2d>& points() const { return points_; }
  // Arc length at each point: cumulative_s()[0] == 0, back() == length().
  const std::vector<double>& cumulative_s() const { return cumulative_s_; }
  const std::vector<Maneuver>& maneuvers() const { return maneuvers_; }
  // [m] total arc length (> 0).
  double length() const { return cumulative_s_.back(); }
  int num_segments() const { return static_cast<int>(points_.size()) - 1; }

  // Segment i runs from points()[i] to points()[i + 1].
  const Eigen::Vector2d& segment_direction(int i) const { return directions_[i]; }  // unit
  double segment_length(int i) const { return cumulative_s_[i + 1] - cumulative_s_[i]; }
  double segment_yaw(int i) const { return yaws_[i]; }  // [rad]

  // Index of the segment holding arc length s (s clamped to [0, length]); a vertex belongs to the
  // segment that starts there, the route end to the last segment.
  int SegmentAt(double s) const;
  // World point at arc length s; s is clamped to [0, length]. Throws if s is not finite.
  Eigen::Vector2d PointAt(double s) const;
  // Unit tangent / tangent yaw [rad] of SegmentAt(s). Throws if s is not finite.
  Eigen::Vector2d TangentAt(double s) const;
  double YawAt(double s) const;

  // Index of the first maneuver with maneuver.s >= s, or maneuvers().size() if none.
  std::size_t FirstManeuverAtOrAfter(double s) const;

  // Grid over the segments for the global localisation; cell size max(4 m, mean segment
  // length, bounding-box extent / 5e5). Built on first use (thread-safe), so a route that is
  // only ever localised with a progress hint never pays for it.
  const SegmentGrid& grid() const;

 private:
  std::vector<Eigen::Vector2d> points_;
  std::vector<double> cumulative_s_;
  std::vector<Eigen::Vector2d> directions_;
  std::vector<double> yaws_;
  std::vector<Maneuver> maneuvers_;
  struct LazyGrid {
    std::once_flag once;
    SegmentGrid grid;
  };
  double grid_cell_m_ = 4.0;
  std::shared_ptr<LazyGrid> grid_ = std::make_shared<LazyGrid>();  // shared by copies
};

}  // namespace sng
