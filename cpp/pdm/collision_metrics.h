// The PDM score's collision-based sub-metrics (NAVSIM v1.1, ANCHORS.md section 5): NC (no at-fault
// collision, nuPlan's collision classification), TTC (constant-velocity projections) and DAC
// (drivable area compliance), for a batch of simulated ego motions in one scene. The one
// implementation behind python/sng/eval/pdm.py and metrics.py (module sng._pdm).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "collision/collision.h"
#include "collision/drivable_area.h"
#include "pdm/polyline.h"

namespace sng::pdm {

// nuPlan's collision types (values = sng.eval.metrics.STOPPED_EGO ...).
enum CollisionKind : int {
  kStoppedEgo = 0,
  kStoppedTrack = 1,
  kActiveFront = 2,
  kActiveRear = 3,
  kActiveLateral = 4,
};

struct CollisionMetricParams {
  double stopped_speed_mps = 5e-2;       // [m/s] a track or ego below this is stopped
  double ttc_min_speed_mps = 5e-3;       // [m/s] TTC skipped at or below this ego speed
  double ahead_angle_rad = 0.5235987755982988;   // [rad] object "ahead": bearing below this
  double behind_angle_rad = 2.6179938779914944;  // [rad] object "behind": bearing above this
  double static_collision_score = 0.5;   // NC of an at-fault hit of a static object, [0, 1]
  double lane_half_width_m = 1.75;       // [m] corridor around a lane centerline, > 0
  std::vector<double> ttc_horizons_s;    // [s] constant-velocity projection times, >= 0
  std::vector<int> ttc_horizon_steps;    // the same in simulation steps (round(h / dt)), >= 0
};

// Throws std::invalid_argument naming CollisionMetricParams.<field> and its value.
void ValidateCollisionMetricParams(const CollisionMetricParams& params);

// Where an ego box is: across lanes (a corner farther than lane_half_width_m from the lane
// nearest the box centre), any corner off the drivable area, in a junction (that lane internal).
struct EgoArea {
  bool multiple_lanes = false;
  bool off_road = false;
  bool in_intersection = false;
  bool Any() const { return multiple_lanes || off_road || in_intersection; }
};

// The static geometry of a scene: drivable area and lane centerlines (world frame).
class SceneGeometry {
 public:
  // lanes: centerlines (n >= 1 points each; one point stands for a point lane); lane_internal:
  // one flag per lane (SUMO internal lane = junction). Throws std::invalid_argument naming
  // lanes[i] / lane_internal on bad input.
  SceneGeometry(collision::DrivableArea area, std::vector<Points2> lanes,
                std::vector<bool> lane_internal, double lane_half_width_m);

  // Throws std::invalid_argument on a non-finite box.
  EgoArea Areas(const collision::Box2& box) const;
  const collision::DrivableArea& area() const { return area_; }

 private:
  collision::DrivableArea area_;
  std::vector<Points2> lanes_;
  std::vector<bool> lane_internal_;
  double lane_half_width_m_;
};

// |angle| [rad] in [0, pi] between the box heading and the direction to (x, y).
double Bearing(const collision::Box2& from, double x, double y);

// nuPlan's classification of one (ego, object) contact: stopped ego, stopped track, rear (the
// object's centre behind the ego, bearing > behind_angle_rad), front (the object touches the ego's
// front bumper strip, 2 cm thick), else lateral.
CollisionKind ClassifyCollision(const collision::Box2& ego, double ego_speed_mps,
                                const collision::Box2& object, double object_speed_mps,
                                const CollisionMetricParams& params);

// Front hits and hits of stopped objects are the ego's fault; lateral ones only while the ego
// straddles lanes, is off the road or in a junction (areas_any).
bool IsAtFault(CollisionKind kind, bool areas_any);

// Per plan (B,): NC in {0, static_collision_score, 1}, the step of the first at-fault
// collision (-1: none), TTC in {0, 1}, DAC in {0, 1}.
struct CollisionScores {
  Eigen::VectorXd nc;
  Eigen::VectorXi first_collision_step;
  Eigen::VectorXd ttc;
  Eigen::VectorXd dac;
};

// Objects of a scene over the simulation steps and the metrics of ego motions against them.
class CollisionScorer {
 public:
  // objects[o][t]: box at step t (NaN pose = absent), object_speed (O, T) [m/s], object_static
  // (O,): static object (NC static_collision_score instead of 0). Throws std::invalid_argument
  // naming the field on a size mismatch, a present box with a non-finite pose or a non-positive
  // extent, or invalid params.
  CollisionScorer(SceneGeometry geometry, std::vector<std::vector<collision::Box2>> objects,
                  Eigen::MatrixXd object_speed, std::vector<bool> object_static,
                  CollisionMetricParams params);

  // ego[b][t]: ego box of plan b at step t (T steps like the objects), ego_speed (B, T) [m/s].
  //
  // NC: only an object's first contact counts; an object already touching the ego at step 0 is
  // ignored. TTC: 0 when an ego box projected at constant velocity speed x h ahead (h in
  // ttc_horizons_s, objects at step t + round(h / dt), held at the last step) hits an object the
  // ego has not touched up to that step and that is ahead, or not behind while the projected box
  // straddles lanes / is off road / in a junction; skipped at ego speeds <= ttc_min_speed_mps.
  // (The projection at h = 0 is the step's own box, which NC's contacts exclude: not tested.)
  // DAC: every corner of every box in the drivable area.
  // Throws std::invalid_argument on a size mismatch or a non-finite ego box.
  CollisionScores Score(const std::vector<std::vector<collision::Box2>>& ego,
                        const Eigen::MatrixXd& ego_speed) const;

  const SceneGeometry& geometry() const { return geometry_; }
  int num_steps() const { return num_steps_; }

 private:
  SceneGeometry geometry_;
  std::vector<std::vector<collision::Box2>> objects_;
  std::vector<std::vector<uint8_t>> present_;  // [object][step]
  Eigen::MatrixXd object_speed_;
  std::vector<bool> object_static_;
  CollisionMetricParams params_;
  int num_steps_ = 0;
};

}  // namespace sng::pdm
