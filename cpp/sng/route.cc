#include "sng/route.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "sng/check.h"

namespace sng {

namespace {

void CheckManeuver(const Maneuver& m, double length, const std::string& field) {
  CheckFinite(m.s, field + ".s");
  if (m.s < -Route::kManeuverSlackM || m.s > length + Route::kManeuverSlackM) {
    throw std::invalid_argument(field + ".s: " + FormatDouble(m.s) + " is outside the route [0, " +
                                FormatDouble(length) + "] m");
  }
  const int action = static_cast<int>(m.action);
  if (action < 1 || action > 8) {
    throw std::invalid_argument(field + ".action: " + std::to_string(action) +
                                " is not a known action in [1, 8] (0 = unknown is invalid)");
  }
  const int hint = static_cast<int>(m.hint);
  if (hint < 1 || hint > 9) {
    throw std::invalid_argument(field + ".hint: " + std::to_string(hint) +
                                " is not a known hint in [1, 9] (0 = unknown is invalid)");
  }
  if (m.exit_number < 0 || m.exit_number > kMaxRoundaboutExit) {
    throw std::invalid_argument(field + ".exit_number: " + std::to_string(m.exit_number) +
                                " is not in [0, " + std::to_string(kMaxRoundaboutExit) + "]");
  }
  // an exit number belongs to entering a roundabout or to its exit (a hint-only maneuver)
  if (m.exit_number > 0 && m.action != Action::kEnterRoundabout &&
      !(m.action == Action::kNone && m.hint == Hint::kTakeRoundaboutExit)) {
    throw std::invalid_argument(field + ".exit_number: " + std::to_string(m.exit_number) +
                                " given for action " + ActionName(m.action) + " and hint " +
                                HintName(m.hint) +
                                " (only enter_roundabout, and a roundabout exit: action none with "
                                "hint take_roundabout_exit, have an exit)");
  }
  if (m.hint == Hint::kTakeRoundaboutExit && m.exit_number == 0) {
    throw std::invalid_argument(field +
                                ".exit_number: 0 with hint take_roundabout_exit (needs >= 1)");
  }
}

}  // namespace

Route::Route(std::vector<Eigen::Vector2d> points, std::vector<Maneuver> maneuvers) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) CheckFinite(points[i], "points[" + std::to_string(i) + "]");
  }
  points_.reserve(points.size());
  for (const Eigen::Vector2d& p : points) {
    if (points_.empty() || (p - points_.back()).norm() >= kMinSegmentLengthM) {
      points_.push_back(p);
    }
  }
  if (points_.size() < 2) {
    throw std::invalid_argument("points: a route needs at least 2 distinct points, got " +
                                std::to_string(points.size()) + " (" +
                                std::to_string(points_.size()) + " distinct)");
  }
  const int n = static_cast<int>(points_.size()) - 1;
  cumulative_s_.resize(points_.size());
  directions_.resize(n);
  yaws_.resize(n);
  cumulative_s_[0] = 0.0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d d = points_[i + 1] - points_[i];
    const double len = d.norm();
    cumulative_s_[i + 1] = cumulative_s_[i] + len;
    directions_[i] = d / len;
    yaws_[i] = std::atan2(d.y(), d.x());
  }
  const double total = length();
  double extent = 0.0;
  for (const Eigen::Vector2d& p : points_) {
    extent = std::max(extent, (p - points_[0]).lpNorm<Eigen::Infinity>());
  }
  grid_cell_m_ = std::max({4.0, total / n, extent / 5e5});
  for (std::size_t k = 0; k < maneuvers.size(); ++k) {
    CheckManeuver(maneuvers[k], total, "maneuvers[" + std::to_string(k) + "]");
    maneuvers[k].s = std::clamp(maneuvers[k].s, 0.0, total);
  }
  std::stable_sort(maneuvers.begin(), maneuvers.end(),
                   [](const Maneuver& a, const Maneuver& b) { return a.s < b.s; });
  maneuvers_ = std::move(maneuvers);
}

const SegmentGrid& Route::grid() const {
  std::call_once(grid_->once, [this] { grid_->grid = SegmentGrid(points_, grid_cell_m_); });
  return grid_->grid;
}

int Route::SegmentAt(double s) const {
  // First vertex with cumulative_s > s, minus one: vertex i belongs to segment i.
  const auto it = std::upper_bound(cumulative_s_.begin(), cumulative_s_.end(), s);
  const int i = static_cast<int>(it - cumulative_s_.begin()) - 1;
  return std::clamp(i, 0, num_segments() - 1);
}

Eigen::Vector2d Route::PointAt(double s) const {
  CheckFinite(s, "s");
  const double sc = std::clamp(s, 0.0, length());
  const int i = SegmentAt(sc);
  return points_[i] + (sc - cumulative_s_[i]) * directions_[i];
}

Eigen::Vector2d Route::TangentAt(double s) const {
  CheckFinite(s, "s");
  return directions_[SegmentAt(s)];
}

double Route::YawAt(double s) const {
  CheckFinite(s, "s");
  return yaws_[SegmentAt(s)];
}

std::size_t Route::FirstManeuverAtOrAfter(double s) const {
  const auto it = std::lower_bound(maneuvers_.begin(), maneuvers_.end(), s,
                                   [](const Maneuver& m, double value) { return m.s < value; });
  return static_cast<std::size_t>(it - maneuvers_.begin());
}

}  // namespace sng
