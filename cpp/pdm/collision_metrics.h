// The PDM score's collision-based sub-metrics (NAVSIM v1.1, docs/definitions.md): NC (no at-fault
// collision, nuPlan's collision classification), TTC (constant-velocity projections) and DAC
// (drivable area compliance), for a batch of simulated ego motions in one scene, following
// NAVSIM's PDMScorer (`_calculate_no_at_fault_collision`, `_calculate_ttc`,
// `_calculate_drivable_area_compliance` in pdm_scorer.py) and `get_collision_type`
// (pdm_scorer_utils.py). The one implementation behind python/sng/eval/pdm.py and metrics.py
// (module sng._pdm).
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
  double stopped_speed_mps = 5e-2;               // [m/s] a track or ego at or below this is stopped
  double ttc_min_speed_mps = 5e-3;               // [m/s] TTC not tested at ego speeds below this
  double ahead_angle_rad = 0.5235987755982988;   // [rad] object "ahead": bearing below this
  double behind_angle_rad = 2.6179938779914944;  // [rad] object "behind": bearing above this
  double static_collision_score = 0.5;           // NC of an at-fault hit of a static object, [0, 1]
  double lane_half_width_m = 1.75;               // [m] corridor around a lane centerline, > 0
  std::vector<double> ttc_horizons_s;            // [s] constant-velocity projection times, >= 0
  std::vector<int> ttc_horizon_steps;  // the same in simulation steps (round(h / dt)), >= 0
  // [m] how far the rear axle (the pose nuPlan's is_agent_ahead / is_agent_behind measure from)
  // is behind the box centre along the heading, finite
  double rear_axle_to_center_m = 0.0;
  // Objects overlapping the ego box at step 0 start on NC's and TTC's ignore lists (NAVSIM's
  // PDM-Closed observation does this with its collided_track_ids; its scorer starts with empty
  // lists: false).
  bool ignore_initial_overlaps = true;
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
  // Whether the point (a rear axle) is in a junction: the lane nearest it is internal (false
  // without lanes). Stands for NAVSIM's is_in_layer(point, INTERSECTION).
  bool InIntersection(double x, double y) const;
  const collision::DrivableArea& area() const { return area_; }

 private:
  collision::DrivableArea area_;
  std::vector<Points2> lanes_;
  std::vector<bool> lane_internal_;
  double lane_half_width_m_;
  size_t NearestLane(const Points2& point) const;
};

// |angle| [rad] in [0, pi] between the heading yaw at (x0, y0) and the direction to (x, y)
// (nuPlan's get_agent_relative_angle); NaN when the two points coincide (nuPlan's arccos of
// 0 / 0), which is then neither ahead nor behind.
double RelativeAngle(double x0, double y0, double yaw, double x, double y);

// The same from a box's centre.
double Bearing(const collision::Box2& from, double x, double y);

// The rear axle (x, y) of an ego box: rear_axle_to_center_m behind its centre.
Eigen::Vector2d RearAxle(const collision::Box2& ego, double rear_axle_to_center_m);

// True when the segment a-b and the box intersect (touching included, as shapely's intersects).
bool SegmentIntersectsBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                          const collision::Box2& box);

// nuPlan's classification of one (ego, object) contact (NAVSIM's get_collision_type): stopped
// ego (ego speed <= stopped_speed_mps), stopped track (object speed <= stopped_speed_mps: pass 0
// for a static object, which nuPlan's is_track_stopped always calls stopped), rear (the object's
// centre behind the ego's rear axle: relative angle > behind_angle_rad), front (the object
// touches the ego's front edge, the segment between its front corners), else lateral.
CollisionKind ClassifyCollision(const collision::Box2& ego, double ego_speed_mps,
                                const collision::Box2& object, double object_speed_mps,
                                const CollisionMetricParams& params);

// Front hits and hits of stopped objects are the ego's fault; lateral ones only while the ego is
// in multiple lanes or off the road (NAVSIM's _calculate_no_at_fault_collision; a junction does
// not count).
bool IsAtFault(CollisionKind kind, bool ego_in_multiple_lanes_or_off_road);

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
  // (O,): static object (NC static_collision_score instead of 0, always a stopped track). An
  // object is a stopped track when its speed at the first step it is present is (NAVSIM
  // classifies with the tracked object as first seen, PDMObservation.unique_objects). Throws
  // std::invalid_argument naming the field on a size mismatch, a present box with a non-finite
  // pose or a non-positive extent, or invalid params.
  CollisionScorer(SceneGeometry geometry, std::vector<std::vector<collision::Box2>> objects,
                  Eigen::MatrixXd object_speed, std::vector<bool> object_static,
                  CollisionMetricParams params);

  // ego[b][t]: ego box of plan b at step t (T steps like the objects), ego_speed (B, T) [m/s].
  // Per plan, as NAVSIM's PDMScorer:
  //
  // NC: each step's contacts are classified from the ego's state at that step
  // (ClassifyCollision); an at-fault one sets NC (0, static objects static_collision_score) and
  // the first at-fault step, a not-at-fault one puts the object on NC's ignore list.
  // TTC: at each step t with ego speed v >= ttc_min_speed_mps, the ego box projected
  // v x h ahead along its heading, h in ttc_horizons_s (0 included), against the objects at step
  // t + round(h / dt) (held at the last step: the scene has no later poses); a hit object that
  // is ahead of the step's rear axle, or not behind it while the step's box is in multiple lanes
  // or off road or its rear axle is in a junction, sets TTC 0; any other hit object goes on
  // TTC's own ignore list and is never tested again.
  // With ignore_initial_overlaps, objects overlapping the box at step 0 start on both lists.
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
  std::vector<double> object_first_speed_;  // speed at the first present step (0 if static)
  CollisionMetricParams params_;
  int num_steps_ = 0;
};

}  // namespace sng::pdm
