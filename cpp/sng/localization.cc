#include "sng/localization.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sng/check.h"

namespace sng {

namespace {

// A candidate must be cheaper by this much to replace the best; within it the smaller segment
// index (smaller s) wins, so near-ties (a route passing over itself) go to the smaller s [m].
constexpr double kTieToleranceM = 1e-6;

struct Candidate {
  int segment = std::numeric_limits<int>::max();
  double t = 0.0;         // [m] along the segment
  double distance = 0.0;  // [m]
  double cost = std::numeric_limits<double>::infinity();
};

// Evaluates segments against the best so far.
class Searcher {
 public:
  Searcher(const Route& route, const Pose2& ego, double weight, Candidate best)
      : route_(route), e_(ego.x, ego.y), yaw_(ego.yaw), weight_(weight), best_(best) {}

  void Visit(int i) {
    const Eigen::Vector2d& a = route_.points()[i];
    const Eigen::Vector2d& d = route_.segment_direction(i);
    const Eigen::Vector2d v = e_ - a;
    const double t = std::clamp(v.dot(d), 0.0, route_.segment_length(i));
    const double dist2 = (v - t * d).squaredNorm();
    // cost >= distance: skip without the square root and the angle when it cannot win.
    const double bound = best_.cost + kTieToleranceM;
    if (dist2 > bound * bound) return;
    const double dist = std::sqrt(dist2);
    const double cost = dist + weight_ * std::abs(WrapAngle(yaw_ - route_.segment_yaw(i)));
    if (cost < best_.cost - kTieToleranceM ||
        (cost <= best_.cost + kTieToleranceM && i < best_.segment)) {
      best_ = Candidate{i, t, dist, cost};
    }
  }

  void VisitRange(int first, int last) {
    for (int i = first; i <= last; ++i) Visit(i);
  }

  // Ring search over the route's grid around the ego; falls back to all segments when the rings
  // would visit more entries than that.
  void VisitGlobal() {
    const SegmentGrid& grid = route_.grid();
    const int nx = grid.nx();
    const int ny = grid.ny();
    const double cell = grid.cell_size();
    const int cx = grid.CellX(e_.x());
    const int cy = grid.CellY(e_.y());
    const int r_first = std::max({0, -cx, cx - (nx - 1), -cy, cy - (ny - 1)});
    const int r_last = std::max({cx, nx - 1 - cx, cy, ny - 1 - cy});
    const long long budget = 4LL * route_.num_segments() + 64;
    long long visited = 0;
    auto visit_cell = [&](int ix, int iy) {
      if (ix < 0 || iy < 0 || ix >= nx || iy >= ny) return;
      const int* end = nullptr;
      const int* begin = grid.CellBegin(ix, iy, &end);
      for (const int* it = begin; it != end; ++it) Visit(*it);
      visited += 1 + (end - begin);
    };
    for (int r = r_first; r <= r_last; ++r) {
      // Cells of ring r are at least (r - 1) cells away from the ego.
      if ((r - 1) * cell - kTieToleranceM > best_.cost + kTieToleranceM) return;
      if (visited > budget) {
        VisitRange(0, route_.num_segments() - 1);
        return;
      }
      if (r == 0) {
        visit_cell(cx, cy);
        continue;
      }
      for (int ix = std::max(cx - r, 0); ix <= std::min(cx + r, nx - 1); ++ix) {
        visit_cell(ix, cy - r);
        visit_cell(ix, cy + r);
      }
      for (int iy = std::max(cy - r + 1, 0); iy <= std::min(cy + r - 1, ny - 1); ++iy) {
        visit_cell(cx - r, iy);
        visit_cell(cx + r, iy);
      }
      visited += 2 * r;  // empty cells outside the box count towards the budget too
    }
  }

  const Candidate& best() const { return best_; }

 private:
  const Route& route_;
  const Eigen::Vector2d e_;
  const double yaw_;
  const double weight_;
  Candidate best_;
};

Localization ToLocalization(const Route& route, const Pose2& ego, const Candidate& best,
                            const SngParams& params) {
  const int i = best.segment;
  const Eigen::Vector2d& d = route.segment_direction(i);
  const Eigen::Vector2d foot = route.points()[i] + best.t * d;
  const Eigen::Vector2d r = Eigen::Vector2d(ego.x, ego.y) - foot;
  const double cross = d.x() * r.y() - d.y() * r.x();
  Localization out;
  out.s = std::min(route.cumulative_s()[i] + best.t, route.length());
  out.lateral_offset = cross < 0.0 ? -best.distance : best.distance;
  out.heading_error = WrapAngle(ego.yaw - route.segment_yaw(i));
  out.off_route = best.distance > params.off_route_threshold_m;
  return out;
}

}  // namespace

Localization Localize(const Route& route, const Pose2& ego, std::optional<double> s_hint,
                      const SngParams& params) {
  CheckPose(ego, "ego");
  params.Validate();
  Searcher search(route, ego, params.heading_weight_m_per_rad, Candidate{});
  if (s_hint.has_value()) {
    CheckFinite(*s_hint, "s_hint");
    const double hint = std::clamp(*s_hint, 0.0, route.length());
    search.VisitRange(route.SegmentAt(hint - params.search_back_m),
                      route.SegmentAt(hint + params.search_ahead_m));
    if (search.best().distance > params.off_route_threshold_m) search.VisitGlobal();
  } else {
    search.VisitGlobal();
  }
  return ToLocalization(route, ego, search.best(), params);
}

Localization LocalizeExhaustive(const Route& route, const Pose2& ego, const SngParams& params) {
  CheckPose(ego, "ego");
  params.Validate();
  Searcher search(route, ego, params.heading_weight_m_per_rad, Candidate{});
  search.VisitRange(0, route.num_segments() - 1);
  return ToLocalization(route, ego, search.best(), params);
}

}  // namespace sng
