#include "pdm/collision_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "pdm/float_mod.h"

namespace sng::pdm {
namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void Fail(const std::string& what, double value, const char* rule) {
  std::ostringstream s;
  s << what << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

// Distance of a point to a lane centerline: to its nearest point (also beyond the lane's ends,
// where the signed lateral offset of ProjectPoints is 0 for a point on the end segment's
// extension), or to the point of a one-point lane.
double LaneDistance(const Points2& lane, const Points2& point) {
  const Eigen::Vector2d p = point.row(0).transpose();
  double best = (p - lane.row(0).transpose()).squaredNorm();
  for (Eigen::Index k = 0; k + 1 < lane.rows(); ++k) {
    const Eigen::Vector2d a = lane.row(k).transpose();
    const Eigen::Vector2d d = lane.row(k + 1).transpose() - a;
    const double len2 = d.squaredNorm();
    const double u = len2 > 0.0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - a - u * d).squaredNorm());
  }
  return std::sqrt(best);
}

}  // namespace

void ValidateCollisionMetricParams(const CollisionMetricParams& p) {
  const std::string n = "CollisionMetricParams.";
  if (!(std::isfinite(p.stopped_speed_mps) && p.stopped_speed_mps >= 0.0)) {
    Fail(n + "stopped_speed_mps", p.stopped_speed_mps, "finite and >= 0");
  }
  if (!(std::isfinite(p.ttc_min_speed_mps) && p.ttc_min_speed_mps >= 0.0)) {
    Fail(n + "ttc_min_speed_mps", p.ttc_min_speed_mps, "finite and >= 0");
  }
  if (!(std::isfinite(p.ahead_angle_rad) && p.ahead_angle_rad >= 0.0 && p.ahead_angle_rad <= kPi)) {
    Fail(n + "ahead_angle_rad", p.ahead_angle_rad, "in [0, pi]");
  }
  if (!(std::isfinite(p.behind_angle_rad) && p.behind_angle_rad >= 0.0 &&
        p.behind_angle_rad <= kPi)) {
    Fail(n + "behind_angle_rad", p.behind_angle_rad, "in [0, pi]");
  }
  if (!(p.static_collision_score >= 0.0 && p.static_collision_score <= 1.0)) {
    Fail(n + "static_collision_score", p.static_collision_score, "in [0, 1]");
  }
  if (!(std::isfinite(p.lane_half_width_m) && p.lane_half_width_m > 0.0)) {
    Fail(n + "lane_half_width_m", p.lane_half_width_m, "finite and > 0");
  }
  if (!std::isfinite(p.rear_axle_to_center_m)) {
    Fail(n + "rear_axle_to_center_m", p.rear_axle_to_center_m, "finite");
  }
  if (p.ttc_horizon_steps.size() != p.ttc_horizons_s.size()) {
    throw std::invalid_argument(
        n + "ttc_horizon_steps must have " + std::to_string(p.ttc_horizons_s.size()) +
        " entries like ttc_horizons_s, got " + std::to_string(p.ttc_horizon_steps.size()));
  }
  for (size_t k = 0; k < p.ttc_horizons_s.size(); ++k) {
    if (!(std::isfinite(p.ttc_horizons_s[k]) && p.ttc_horizons_s[k] >= 0.0)) {
      Fail(n + "ttc_horizons_s[" + std::to_string(k) + "]", p.ttc_horizons_s[k], "finite and >= 0");
    }
    if (p.ttc_horizon_steps[k] < 0) {
      Fail(n + "ttc_horizon_steps[" + std::to_string(k) + "]", p.ttc_horizon_steps[k], ">= 0");
    }
  }
}

SceneGeometry::SceneGeometry(collision::DrivableArea area, std::vector<Points2> lanes,
                             std::vector<bool> lane_internal, double lane_half_width_m)
    : area_(std::move(area)),
      lanes_(std::move(lanes)),
      lane_internal_(std::move(lane_internal)),
      lane_half_width_m_(lane_half_width_m) {
  if (lane_internal_.size() != lanes_.size()) {
    throw std::invalid_argument("lane_internal must have " + std::to_string(lanes_.size()) +
                                " flags (one per lane), got " +
                                std::to_string(lane_internal_.size()));
  }
  for (size_t i = 0; i < lanes_.size(); ++i) {
    const std::string name = "lanes[" + std::to_string(i) + "]";
    if (lanes_[i].rows() < 1) {
      throw std::invalid_argument(name + " must have at least 1 point, got 0");
    }
    for (Eigen::Index k = 0; k < lanes_[i].rows(); ++k) {
      for (int c = 0; c < 2; ++c) {
        if (!std::isfinite(lanes_[i](k, c))) {
          Fail(name + "[" + std::to_string(k) + ", " + std::to_string(c) + "]", lanes_[i](k, c),
               "finite");
        }
      }
    }
  }
  if (!(std::isfinite(lane_half_width_m_) && lane_half_width_m_ > 0.0)) {
    Fail("lane_half_width_m", lane_half_width_m_, "finite and > 0");
  }
}

size_t SceneGeometry::NearestLane(const Points2& point) const {
  // Ties (and NaN) as numpy's argmin: the first.
  size_t own = 0;
  double best = LaneDistance(lanes_[0], point);
  for (size_t j = 1; j < lanes_.size() && !std::isnan(best); ++j) {
    const double d = LaneDistance(lanes_[j], point);
    if (std::isnan(d) || d < best) best = d, own = j;
  }
  return own;
}

bool SceneGeometry::InIntersection(double x, double y) const {
  if (!(std::isfinite(x) && std::isfinite(y))) {
    Fail("InIntersection point", std::isfinite(x) ? y : x, "finite");
  }
  if (lanes_.empty()) return false;
  Points2 point(1, 2);
  point << x, y;
  return lane_internal_[NearestLane(point)];
}

EgoArea SceneGeometry::Areas(const collision::Box2& box) const {
  collision::ValidateBox(box, "box");
  EgoArea out;
  const auto inside = area_.CornersInside(box);
  out.off_road = !(inside[0] && inside[1] && inside[2] && inside[3]);
  if (lanes_.empty()) return out;
  Points2 centre(1, 2);
  centre << box.x, box.y;
  const size_t own = NearestLane(centre);
  out.in_intersection = lane_internal_[own];
  const auto corners = collision::BoxCorners(box);
  double worst = 0.0;
  Points2 corner(1, 2);
  for (const auto& c : corners) {
    corner << c.x(), c.y();
    worst = std::max(worst, LaneDistance(lanes_[own], corner));
  }
  out.multiple_lanes = worst > lane_half_width_m_;
  return out;
}

double RelativeAngle(double x0, double y0, double yaw, double x, double y) {
  const double dx = x - x0, dy = y - y0;
  if (dx == 0.0 && dy == 0.0) return std::numeric_limits<double>::quiet_NaN();
  const double a = std::atan2(dy, dx) - yaw;
  return std::abs(FloorMod(a + kPi, 2.0 * kPi) - kPi);
}

double Bearing(const collision::Box2& from, double x, double y) {
  return RelativeAngle(from.x, from.y, from.yaw, x, y);
}

Eigen::Vector2d RearAxle(const collision::Box2& ego, double rear_axle_to_center_m) {
  return {ego.x - rear_axle_to_center_m * std::cos(ego.yaw),
          ego.y - rear_axle_to_center_m * std::sin(ego.yaw)};
}

bool SegmentIntersectsBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                          const collision::Box2& box) {
  // Liang-Barsky clipping of the segment against the box in the box's frame (closed sets).
  const double c = std::cos(box.yaw), s = std::sin(box.yaw);
  const Eigen::Vector2d pa(c * (a.x() - box.x) + s * (a.y() - box.y),
                           -s * (a.x() - box.x) + c * (a.y() - box.y));
  const Eigen::Vector2d pb(c * (b.x() - box.x) + s * (b.y() - box.y),
                           -s * (b.x() - box.x) + c * (b.y() - box.y));
  const Eigen::Vector2d d = pb - pa;
  const double half[2] = {0.5 * box.length, 0.5 * box.width};
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 2; ++k) {
    const double p[2] = {-d[k], d[k]};
    const double q[2] = {pa[k] + half[k], half[k] - pa[k]};
    for (int j = 0; j < 2; ++j) {
      if (p[j] == 0.0) {
        if (q[j] < 0.0) return false;  // parallel to this side and outside it
        continue;
      }
      const double r = q[j] / p[j];
      if (p[j] < 0.0) {
        t0 = std::max(t0, r);
      } else {
        t1 = std::min(t1, r);
      }
      if (t0 > t1) return false;
    }
  }
  return true;
}

CollisionKind ClassifyCollision(const collision::Box2& ego, double ego_speed_mps,
                                const collision::Box2& object, double object_speed_mps,
                                const CollisionMetricParams& params) {
  if (ego_speed_mps <= params.stopped_speed_mps) return kStoppedEgo;
  if (object_speed_mps <= params.stopped_speed_mps) return kStoppedTrack;
  const Eigen::Vector2d rear = RearAxle(ego, params.rear_axle_to_center_m);
  if (RelativeAngle(rear.x(), rear.y(), ego.yaw, object.x, object.y) > params.behind_angle_rad) {
    return kActiveRear;
  }
  const auto corners = collision::BoxCorners(ego);  // FL, RL, RR, FR
  if (SegmentIntersectsBox(corners[0], corners[3], object)) return kActiveFront;
  return kActiveLateral;
}

bool IsAtFault(CollisionKind kind, bool ego_in_multiple_lanes_or_off_road) {
  return kind == kStoppedTrack || kind == kActiveFront ||
         (kind == kActiveLateral && ego_in_multiple_lanes_or_off_road);
}

CollisionScorer::CollisionScorer(SceneGeometry geometry,
                                 std::vector<std::vector<collision::Box2>> objects,
                                 Eigen::MatrixXd object_speed, std::vector<bool> object_static,
                                 CollisionMetricParams params)
    : geometry_(std::move(geometry)),
      objects_(std::move(objects)),
      object_speed_(std::move(object_speed)),
      object_static_(std::move(object_static)),
      params_(std::move(params)) {
  ValidateCollisionMetricParams(params_);
  const size_t num_obj = objects_.size();
  num_steps_ = num_obj ? static_cast<int>(objects_[0].size()) : 0;
  if (object_static_.size() != num_obj) {
    throw std::invalid_argument("object_static must have " + std::to_string(num_obj) +
                                " flags (one per object), got " +
                                std::to_string(object_static_.size()));
  }
  if (num_obj && (object_speed_.rows() != static_cast<Eigen::Index>(num_obj) ||
                  object_speed_.cols() != num_steps_)) {
    throw std::invalid_argument("object_speed must have shape (" + std::to_string(num_obj) + ", " +
                                std::to_string(num_steps_) + "), got (" +
                                std::to_string(object_speed_.rows()) + ", " +
                                std::to_string(object_speed_.cols()) + ")");
  }
  present_.assign(num_obj, {});
  object_first_speed_.assign(num_obj, 0.0);
  for (size_t o = 0; o < num_obj; ++o) {
    if (static_cast<int>(objects_[o].size()) != num_steps_) {
      throw std::invalid_argument("objects[" + std::to_string(o) + "] must have " +
                                  std::to_string(num_steps_) + " steps like objects[0], got " +
                                  std::to_string(objects_[o].size()));
    }
    present_[o].resize(objects_[o].size());
    for (size_t t = 0; t < objects_[o].size(); ++t) {
      const auto& b = objects_[o][t];
      present_[o][t] = collision::IsPresent(b);
      if (present_[o][t]) {
        collision::ValidateBox(
            b, ("objects[" + std::to_string(o) + "][" + std::to_string(t) + "]").c_str());
      }
    }
    // The speed NAVSIM's is_track_stopped sees: the object as first seen; static: stopped.
    for (size_t t = 0; t < objects_[o].size() && !object_static_[o]; ++t) {
      if (!present_[o][t]) continue;
      const double v = object_speed_(static_cast<Eigen::Index>(o), static_cast<Eigen::Index>(t));
      if (!std::isfinite(v)) {
        Fail("object_speed[" + std::to_string(o) + ", " + std::to_string(t) + "]", v,
             "finite where the object is present");
      }
      object_first_speed_[o] = v;
      break;
    }
  }
}

CollisionScores CollisionScorer::Score(const std::vector<std::vector<collision::Box2>>& ego,
                                       const Eigen::MatrixXd& ego_speed) const {
  const auto num_plans = static_cast<Eigen::Index>(ego.size());
  const size_t num_obj = objects_.size();
  const int n = num_plans ? static_cast<int>(ego[0].size()) : 0;
  if (ego_speed.rows() != num_plans || (num_plans && ego_speed.cols() != n)) {
    throw std::invalid_argument("ego_speed must have shape (" + std::to_string(num_plans) + ", " +
                                std::to_string(n) + ") like the ego boxes, got (" +
                                std::to_string(ego_speed.rows()) + ", " +
                                std::to_string(ego_speed.cols()) + ")");
  }
  for (Eigen::Index b = 0; b < num_plans; ++b) {
    const auto& row = ego[static_cast<size_t>(b)];
    if (static_cast<int>(row.size()) != n) {
      throw std::invalid_argument("ego[" + std::to_string(b) + "] must have " + std::to_string(n) +
                                  " steps like ego[0], got " + std::to_string(row.size()));
    }
    for (int t = 0; t < n; ++t) {
      const std::string at = "[" + std::to_string(b) + "][" + std::to_string(t) + "]";
      collision::ValidateBox(row[static_cast<size_t>(t)], ("ego" + at).c_str());
      if (!std::isfinite(ego_speed(b, t))) Fail("ego_speed" + at, ego_speed(b, t), "finite");
    }
  }
  if (num_obj && num_plans && n != num_steps_) {
    throw std::invalid_argument("ego boxes must have " + std::to_string(num_steps_) +
                                " steps like the objects, got " + std::to_string(n));
  }
  CollisionScores out;
  out.nc = Eigen::VectorXd::Ones(num_plans);
  out.first_collision_step = Eigen::VectorXi::Constant(num_plans, -1);
  out.ttc = Eigen::VectorXd::Ones(num_plans);
  out.dac = Eigen::VectorXd::Ones(num_plans);
  const double d_rear = params_.rear_axle_to_center_m;
  std::vector<uint8_t> nc_ignored(num_obj), ttc_ignored(num_obj);  // per-plan ignore lists
  for (Eigen::Index b = 0; b < num_plans; ++b) {
    const auto& boxes = ego[static_cast<size_t>(b)];
    for (int t = 0; t < n && out.dac(b) > 0.0; ++t) {
      const auto inside = geometry_.area().CornersInside(boxes[static_cast<size_t>(t)]);
      if (!(inside[0] && inside[1] && inside[2] && inside[3])) out.dac(b) = 0.0;
    }
    if (!num_obj || !n) continue;
    std::fill(nc_ignored.begin(), nc_ignored.end(), 0);
    if (params_.ignore_initial_overlaps) {
      for (size_t o = 0; o < num_obj; ++o) {
        nc_ignored[o] =
            present_[o][0] && collision::BoxesOverlapUnchecked(boxes[0], objects_[o][0]);
      }
    }
    ttc_ignored = nc_ignored;
    double nc = 1.0;
    int first = -1;
    bool ttc_zero = false;
    for (int t = 0; t < n; ++t) {
      const auto& box = boxes[static_cast<size_t>(t)];
      const auto step = static_cast<size_t>(t);
      const double v = ego_speed(b, t);
      // The step's areas, computed once when a rule needs them.
      bool have_areas = false;
      bool lanes_or_off_road = false;
      auto in_lanes_or_off_road = [&]() {
        if (!have_areas) {
          const EgoArea a = geometry_.Areas(box);
          lanes_or_off_road = a.multiple_lanes || a.off_road;
          have_areas = true;
        }
        return lanes_or_off_road;
      };
      // NC (_calculate_no_at_fault_collision): every contact with an object not yet ignored.
      for (size_t o = 0; o < num_obj; ++o) {
        const auto& obj = objects_[o][step];
        if (nc_ignored[o] || !present_[o][step] || !collision::BoxesOverlapUnchecked(box, obj)) {
          continue;
        }
        const auto kind = ClassifyCollision(box, v, obj, object_first_speed_[o], params_);
        const bool lateral_fault = kind == kActiveLateral && in_lanes_or_off_road();
        if (!IsAtFault(kind, lateral_fault)) {
          nc_ignored[o] = 1;
          continue;
        }
        nc = std::min(nc, object_static_[o] ? params_.static_collision_score : 0.0);
        if (first < 0) first = t;
      }
      // TTC (_calculate_ttc): constant-velocity projections from this step.
      if (ttc_zero || v < params_.ttc_min_speed_mps) continue;
      const Eigen::Vector2d rear = RearAxle(box, d_rear);
      bool have_junction = false, junction = false;
      for (size_t k = 0; k < params_.ttc_horizons_s.size() && !ttc_zero; ++k) {
        const double d = v * params_.ttc_horizons_s[k];
        collision::Box2 proj = box;
        proj.x += d * std::cos(box.yaw);
        proj.y += d * std::sin(box.yaw);
        const auto at = static_cast<size_t>(std::min(t + params_.ttc_horizon_steps[k], n - 1));
        for (size_t o = 0; o < num_obj && !ttc_zero; ++o) {
          if (ttc_ignored[o] || !present_[o][at]) continue;
          const auto& obj = objects_[o][at];
          if (!collision::BoxesOverlapUnchecked(proj, obj)) continue;
          const double ang = RelativeAngle(rear.x(), rear.y(), box.yaw, obj.x, obj.y);
          const bool ahead = ang < params_.ahead_angle_rad;
          const bool behind = ang > params_.behind_angle_rad;
          bool infraction = ahead;
          if (!ahead && !behind) {
            if (!have_junction) {
              junction = geometry_.InIntersection(rear.x(), rear.y());
              have_junction = true;
            }
            infraction = in_lanes_or_off_road() || junction;
          }
          if (infraction) {
            ttc_zero = true;
          } else {
            ttc_ignored[o] = 1;
          }
        }
      }
    }
    out.nc(b) = nc;
    out.first_collision_step(b) = first;
    out.ttc(b) = ttc_zero ? 0.0 : 1.0;
  }
  return out;
}

}  // namespace sng::pdm
