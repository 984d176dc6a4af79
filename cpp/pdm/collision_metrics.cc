#include "pdm/collision_metrics.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "pdm/float_mod.h"

namespace sng::pdm {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kBumperStripM = 0.02;  // [m] thickness of the box that stands for the bumper

[[noreturn]] void Fail(const std::string& what, double value, const char* rule) {
  std::ostringstream s;
  s << what << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

collision::Box2 FrontBumper(const collision::Box2& ego) {
  collision::Box2 out = ego;
  const double shift = 0.5 * (ego.length - kBumperStripM);
  out.x += shift * std::cos(ego.yaw);
  out.y += shift * std::sin(ego.yaw);
  out.length = kBumperStripM;
  return out;
}

// Distance of a point to a lane centerline: |lateral| of the projection, or the distance to
// the point of a one-point lane.
double LaneDistance(const Points2& lane, const Points2& point) {
  if (lane.rows() == 1) return (point.row(0) - lane.row(0)).norm();
  return std::abs(ProjectPoints(point, lane).lateral(0));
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
  if (!(std::isfinite(p.ahead_angle_rad) && p.ahead_angle_rad >= 0.0 &&
        p.ahead_angle_rad <= kPi)) {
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
  if (p.ttc_horizon_steps.size() != p.ttc_horizons_s.size()) {
    throw std::invalid_argument(n + "ttc_horizon_steps must have " +
                                std::to_string(p.ttc_horizons_s.size()) +
                                " entries like ttc_horizons_s, got " +
                                std::to_string(p.ttc_horizon_steps.size()));
  }
  for (size_t k = 0; k < p.ttc_horizons_s.size(); ++k) {
    if (!(std::isfinite(p.ttc_horizons_s[k]) && p.ttc_horizons_s[k] >= 0.0)) {
      Fail(n + "ttc_horizons_s[" + std::to_string(k) + "]", p.ttc_horizons_s[k],
           "finite and >= 0");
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

EgoArea SceneGeometry::Areas(const collision::Box2& box) const {
  collision::ValidateBox(box, "box");
  EgoArea out;
  const auto inside = area_.CornersInside(box);
  out.off_road = !(inside[0] && inside[1] && inside[2] && inside[3]);
  if (lanes_.empty()) return out;
  Points2 centre(1, 2);
  centre << box.x, box.y;
  // The lane nearest the centre; ties (and NaN) as numpy's argmin: the first.
  size_t own = 0;
  double best = LaneDistance(lanes_[0], centre);
  for (size_t j = 1; j < lanes_.size() && !std::isnan(best); ++j) {
    const double d = LaneDistance(lanes_[j], centre);
    if (std::isnan(d) || d < best) best = d, own = j;
  }
  out.in_intersection = lane_internal_[own];
  const auto corners = collision::BoxCorners(box);
  Points2 pts(4, 2);
  for (int k = 0; k < 4; ++k) pts.row(k) = corners[static_cast<size_t>(k)].transpose();
  const Points2& lane = lanes_[own];
  double worst = 0.0;
  if (lane.rows() >= 2) {
    const Eigen::VectorXd lat = ProjectPoints(pts, lane).lateral.cwiseAbs();
    worst = lat.maxCoeff();
  } else {
    for (int k = 0; k < 4; ++k) worst = std::max(worst, (pts.row(k) - lane.row(0)).norm());
  }
  out.multiple_lanes = worst > lane_half_width_m_;
  return out;
}

double Bearing(const collision::Box2& from, double x, double y) {
  const double a = std::atan2(y - from.y, x - from.x) - from.yaw;
  return std::abs(FloorMod(a + kPi, 2.0 * kPi) - kPi);
}

CollisionKind ClassifyCollision(const collision::Box2& ego, double ego_speed_mps,
                                const collision::Box2& object, double object_speed_mps,
                                const CollisionMetricParams& params) {
  if (ego_speed_mps <= params.stopped_speed_mps) return kStoppedEgo;
  if (object_speed_mps <= params.stopped_speed_mps) return kStoppedTrack;
  if (Bearing(ego, object.x, object.y) > params.behind_angle_rad) return kActiveRear;
  if (collision::BoxesOverlap(FrontBumper(ego), object)) return kActiveFront;
  return kActiveLateral;
}

bool IsAtFault(CollisionKind kind, bool areas_any) {
  return kind == kStoppedTrack || kind == kActiveFront || (kind == kActiveLateral && areas_any);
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
    throw std::invalid_argument("object_speed must have shape (" + std::to_string(num_obj) +
                                ", " + std::to_string(num_steps_) + "), got (" +
                                std::to_string(object_speed_.rows()) + ", " +
                                std::to_string(object_speed_.cols()) + ")");
  }
  present_.assign(num_obj, {});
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
  }
}

CollisionScores CollisionScorer::Score(const std::vector<std::vector<collision::Box2>>& ego,
                                       const Eigen::MatrixXd& ego_speed) const {
  const auto num_plans = static_cast<Eigen::Index>(ego.size());
  const size_t num_obj = objects_.size();
  const int n = num_plans ? static_cast<int>(ego[0].size()) : 0;
  if (ego_speed.rows() != num_plans || (num_plans && ego_speed.cols() != n)) {
    throw std::invalid_argument("ego_speed must have shape (" + std::to_string(num_plans) +
                                ", " + std::to_string(n) + ") like the ego boxes, got (" +
                                std::to_string(ego_speed.rows()) + ", " +
                                std::to_string(ego_speed.cols()) + ")");
  }
  for (Eigen::Index b = 0; b < num_plans; ++b) {
    const auto& row = ego[static_cast<size_t>(b)];
    if (static_cast<int>(row.size()) != n) {
      throw std::invalid_argument("ego[" + std::to_string(b) + "] must have " +
                                  std::to_string(n) + " steps like ego[0], got " +
                                  std::to_string(row.size()));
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
  std::vector<uint8_t> touched(num_obj);  // the object has touched the ego up to this step
  for (Eigen::Index b = 0; b < num_plans; ++b) {
    const auto& boxes = ego[static_cast<size_t>(b)];
    for (int t = 0; t < n && out.dac(b) > 0.0; ++t) {
      const auto inside = geometry_.area().CornersInside(boxes[static_cast<size_t>(t)]);
      if (!(inside[0] && inside[1] && inside[2] && inside[3])) out.dac(b) = 0.0;
    }
    if (!num_obj) continue;
    std::fill(touched.begin(), touched.end(), 0);
    double nc = 1.0;
    int first = -1;
    bool ttc_zero = false;
    for (int t = 0; t < n; ++t) {
      const auto& box = boxes[static_cast<size_t>(t)];
      const double v = ego_speed(b, t);
      // NC: the first contact of each object (contacts at step 0 are ignored).
      const auto step = static_cast<size_t>(t);
      for (size_t o = 0; o < num_obj; ++o) {
        const auto& obj = objects_[o][step];
        if (touched[o] || !present_[o][step] || !collision::BoxesOverlapUnchecked(box, obj)) {
          continue;
        }
        touched[o] = 1;
        if (t == 0) continue;
        const double obj_speed = object_speed_(static_cast<Eigen::Index>(o), t);
        const auto kind = ClassifyCollision(box, v, obj, obj_speed, params_);
        const bool areas = kind == kActiveLateral && geometry_.Areas(box).Any();
        if (!IsAtFault(kind, areas)) continue;
        nc = std::min(nc, object_static_[o] ? params_.static_collision_score : 0.0);
        if (first < 0) first = t;
      }
      // TTC: constant-velocity projections against objects not touched so far.
      if (ttc_zero || !(v > params_.ttc_min_speed_mps)) continue;
      for (size_t k = 0; k < params_.ttc_horizons_s.size() && !ttc_zero; ++k) {
        const double h = params_.ttc_horizons_s[k];
        if (h == 0.0) continue;  // the step's own box: its contacts are NC's
        const double d = v * h;
        collision::Box2 proj = box;
        proj.x += d * std::cos(box.yaw);
        proj.y += d * std::sin(box.yaw);
        const int at = std::min(t + params_.ttc_horizon_steps[k], n - 1);
        for (size_t o = 0; o < num_obj && !ttc_zero; ++o) {
          if (touched[o] || !present_[o][static_cast<size_t>(at)]) continue;
          const auto& obj = objects_[o][static_cast<size_t>(at)];
          if (!collision::BoxesOverlapUnchecked(proj, obj)) continue;
          const double ang = Bearing(proj, obj.x, obj.y);
          if (ang < params_.ahead_angle_rad) {
            ttc_zero = true;
          } else if (ang <= params_.behind_angle_rad && geometry_.Areas(proj).Any()) {
            ttc_zero = true;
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
