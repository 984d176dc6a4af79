#include "pdm/collision_metrics.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sng::pdm {
namespace {

using collision::Box2;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr int kSteps = 41;
constexpr double kDt = 0.1;

CollisionMetricParams Params() {
  CollisionMetricParams p;
  p.ttc_horizons_s = {0.0, 0.3, 0.6, 0.9};
  p.ttc_horizon_steps = {0, 3, 6, 9};
  p.rear_axle_to_center_m = 1.4;
  return p;
}

// A straight two-lane road along +x (lanes at y = 0 and y = 3.5), drivable for x in [-50, 250].
SceneGeometry Road() {
  collision::DrivableArea area({{{-50, -1.75}, {250, -1.75}, {250, 5.25}, {-50, 5.25}}});
  Points2 lane0(2, 2), lane1(2, 2);
  lane0 << -50, 0, 250, 0;
  lane1 << -50, 3.5, 250, 3.5;
  return SceneGeometry(std::move(area), {lane0, lane1}, {false, false}, 1.75);
}

// Boxes of a vehicle moving along +x at speed from x0 in lane y.
std::vector<Box2> Track(double x0, double y, double speed) {
  std::vector<Box2> out(kSteps);
  for (int t = 0; t < kSteps; ++t) out[t] = Box2{x0 + speed * kDt * t, y, 0.0, 4.5, 1.9};
  return out;
}

struct Case {
  std::string name;
  std::vector<std::vector<Box2>> objects;
  std::vector<bool> is_static;
  double ego_speed;
  double nc, ttc;
  int first;
};

TEST(CollisionScorer, Table) {
  const double v = 10.0;
  std::vector<Box2> absent(kSteps, Box2{kNan, kNan, kNan, 4.5, 1.9});
  const std::vector<Case> cases = {
      {"empty", {}, {}, v, 1.0, 1.0, -1},
      {"one far ahead", {Track(200.0, 0.0, v)}, {false}, v, 1.0, 1.0, -1},
      {"standing ahead: at fault", {Track(30.0, 0.0, 0.0)}, {false}, v, 0.0, 0.0, 26},
      {"static object: half", {Track(30.0, 0.0, 0.0)}, {true}, v, 0.5, 0.0, 26},
      {"duplicates: same object twice",
       {Track(30.0, 0.0, 0.0), Track(30.0, 0.0, 0.0)},
       {false, false},
       v,
       0.0,
       0.0,
       26},
      {"other lane: clear", {Track(30.0, 3.5, 0.0)}, {false}, v, 1.0, 1.0, -1},
      {"touching at step 0: ignored", {Track(2.0, 0.0, v)}, {false}, v, 1.0, 1.0, -1},
      {"NaN poses: absent", {absent}, {false}, v, 1.0, 1.0, -1},
      // NC: a rear hit is not the ego's fault. TTC: the 0.9 s projection meets the faster
      // object first when it is 4.5 m behind the projected centre, 5.9 m ahead of the current
      // rear axle: ahead (NAVSIM measures from the current rear axle).
      {"faster from behind: rear, not at fault",
       {Track(-12.0, 0.0, 16.0)},
       {false},
       v,
       1.0,
       0.0,
       -1},
      {"slower ahead in the other lane, cutting nothing",
       {Track(20.0, 3.5, 5.0)},
       {false},
       v,
       1.0,
       1.0,
       -1},
  };
  const auto ego = Track(0.0, 0.0, v);
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    Eigen::MatrixXd speeds(c.objects.size(), kSteps);
    for (size_t o = 0; o < c.objects.size(); ++o) {
      for (int t = 0; t < kSteps; ++t) {
        speeds(o, t) = t ? (c.objects[o][t].x - c.objects[o][t - 1].x) / kDt
                         : (c.objects[o][1].x - c.objects[o][0].x) / kDt;
      }
    }
    const CollisionScorer scorer(Road(), c.objects, speeds, c.is_static, Params());
    std::vector<Box2> boxes = ego;
    for (int t = 0; t < kSteps; ++t) boxes[t].x = c.ego_speed * kDt * t;
    const auto s = scorer.Score({boxes}, Eigen::MatrixXd::Constant(1, kSteps, c.ego_speed));
    EXPECT_EQ(s.nc(0), c.nc);
    EXPECT_EQ(s.ttc(0), c.ttc);
    EXPECT_EQ(s.first_collision_step(0), c.first);
    EXPECT_EQ(s.dac(0), 1.0);
  }
}

TEST(CollisionScorer, DegenerateSizesAndDac) {
  const CollisionScorer scorer(Road(), {Track(30.0, 0.0, 0.0)}, Eigen::MatrixXd::Zero(1, kSteps),
                               {false}, Params());
  for (int plans : {0, 1, 2, 3, 100}) {
    std::vector<std::vector<Box2>> ego(plans, Track(0.0, 0.0, 0.0));
    const auto s = scorer.Score(ego, Eigen::MatrixXd::Zero(plans, kSteps));
    ASSERT_EQ(s.nc.size(), plans);
    for (int b = 0; b < plans; ++b) EXPECT_EQ(s.dac(b), 1.0);
  }
  // Off the road: DAC 0; a standing ego is never at fault.
  const auto s = scorer.Score({Track(0.0, 6.0, 0.0)}, Eigen::MatrixXd::Zero(1, kSteps));
  EXPECT_EQ(s.dac(0), 0.0);
  EXPECT_EQ(s.nc(0), 1.0);
}

TEST(CollisionScorer, BadInputNamesTheField) {
  const CollisionScorer scorer(Road(), {}, Eigen::MatrixXd::Zero(0, 0), {}, Params());
  auto ego = Track(0.0, 0.0, 1.0);
  ego[3].y = kNan;
  try {
    scorer.Score({ego}, Eigen::MatrixXd::Zero(1, kSteps));
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ego[0][3].y"), std::string::npos) << e.what();
  }
  EXPECT_THROW(scorer.Score({Track(0.0, 0.0, 1.0)}, Eigen::MatrixXd::Zero(1, 3)),
               std::invalid_argument);
  EXPECT_THROW(scorer.Score({Track(0.0, 0.0, 1.0)}, Eigen::MatrixXd::Constant(1, kSteps, kNan)),
               std::invalid_argument);
  auto bad = Track(0.0, 0.0, 1.0);
  bad[2].length = 0.0;
  EXPECT_THROW(CollisionScorer(Road(), {bad}, Eigen::MatrixXd::Zero(1, kSteps), {false}, Params()),
               std::invalid_argument);
  auto params = Params();
  params.ttc_horizon_steps.pop_back();
  EXPECT_THROW(ValidateCollisionMetricParams(params), std::invalid_argument);
  EXPECT_THROW(SceneGeometry(collision::DrivableArea({}), {Points2(0, 2)}, {false}, 1.75),
               std::invalid_argument);
}

TEST(SceneGeometry, Areas) {
  const SceneGeometry road = Road();
  EXPECT_FALSE(road.Areas(Box2{10, 0, 0, 4.5, 1.9}).Any());
  const EgoArea across = road.Areas(Box2{10, 1.6, 0, 4.5, 1.9});
  EXPECT_TRUE(across.multiple_lanes);
  EXPECT_FALSE(across.off_road);
  EXPECT_TRUE(road.Areas(Box2{10, -1.5, 0, 4.5, 1.9}).off_road);
  // No lanes: only the drivable area counts.
  const SceneGeometry bare(collision::DrivableArea({}), {}, {}, 1.75);
  const EgoArea a = bare.Areas(Box2{0, 0, 0, 4.5, 1.9});
  EXPECT_TRUE(a.off_road);
  EXPECT_FALSE(a.multiple_lanes || a.in_intersection);
}

// Scores one plan of a box moving along +x at ego_speed from x = 0 against the objects.
CollisionScores ScoreOne(const std::vector<std::vector<Box2>>& objects,
                         const Eigen::MatrixXd& object_speed, double ego_speed,
                         CollisionMetricParams params = Params()) {
  const CollisionScorer scorer(Road(), objects, object_speed,
                               std::vector<bool>(objects.size(), false), params);
  return scorer.Score({Track(0.0, 0.0, ego_speed)},
                      Eigen::MatrixXd::Constant(1, kSteps, ego_speed));
}

TEST(CollisionScorer, StoppedTrackIsJudgedAsTheObjectWasFirstSeen) {
  // A car alongside on the left, 0.5 m behind the ego's centre at its speed, 2 m aside (clear)
  // until step 10, then 1.8 m aside (overlap 0.1 m); moving when first seen, its speed row 0
  // after: nuPlan's is_track_stopped sees the object as first seen (moving), so the side
  // contact is lateral (0.9 m ahead of the rear axle, short of the front edge), the ego in its
  // lane: not at fault. With the speed 0 from the start: a stopped track, at fault.
  std::vector<Box2> car = Track(-0.5, 2.0, 5.0);
  for (int t = 10; t < kSteps; ++t) car[t].y = 1.8;
  Eigen::MatrixXd moving = Eigen::MatrixXd::Constant(1, kSteps, 0.0);
  moving(0, 0) = 5.0;
  EXPECT_EQ(ScoreOne({car}, moving, 5.0).nc(0), 1.0);
  EXPECT_EQ(ScoreOne({car}, Eigen::MatrixXd::Zero(1, kSteps), 5.0).nc(0), 0.0);
}

TEST(CollisionScorer, InitialOverlapsAreIgnoredOnlyWhenAsked) {
  // A standing car overlapping the ego's front at step 0 (centre 4 m ahead of the ego's).
  std::vector<Box2> car = Track(4.0, 0.0, 0.0);
  const Eigen::MatrixXd still = Eigen::MatrixXd::Zero(1, kSteps);
  const auto ignored = ScoreOne({car}, still, 5.0);
  EXPECT_EQ(ignored.nc(0), 1.0);
  EXPECT_EQ(ignored.ttc(0), 1.0);
  auto params = Params();
  params.ignore_initial_overlaps = false;  // NAVSIM's scorer: tested from step 0 on
  const auto tested = ScoreOne({car}, still, 5.0, params);
  EXPECT_EQ(tested.nc(0), 0.0);  // stopped track
  EXPECT_EQ(tested.first_collision_step(0), 0);
  EXPECT_EQ(tested.ttc(0), 0.0);  // the 0 s projection at step 0, ahead
}

TEST(CollisionScorer, TtcIsTestedFromTheMinimumSpeedOn) {
  // NAVSIM skips TTC below the threshold (speed < 5e-3), not at it. A car standing 4.7 m ahead
  // (1.5 cm gap): only the projections reach it, and only at ego speeds that move the box.
  std::vector<Box2> car = Track(4.565, 0.0, 0.0);
  const Eigen::MatrixXd still = Eigen::MatrixXd::Zero(1, kSteps);
  auto params = Params();
  params.ttc_min_speed_mps = 0.05;
  EXPECT_EQ(ScoreOne({car}, still, 0.0499, params).ttc(0), 1.0);
  // At exactly the threshold the box moves 4.5 cm in 0.9 s of projection: it reaches the car.
  // (The ego's own track moves too, into the car, but a standing car hit at 0.05 m/s is a
  // stopped-ego collision: not at fault.)
  const auto at = ScoreOne({car}, still, 0.05, params);
  EXPECT_EQ(at.ttc(0), 0.0);
  EXPECT_EQ(at.nc(0), 1.0);
}

TEST(SegmentIntersectsBox, Cases) {
  const Box2 box{0, 0, 0.3, 4.0, 2.0};
  const auto c = collision::BoxCorners(box);
  const Eigen::Vector2d far1(10, 10), far2(10, -10);
  EXPECT_TRUE(SegmentIntersectsBox({-5, 0}, {5, 0}, box));     // through
  EXPECT_TRUE(SegmentIntersectsBox({0, 0}, {0.1, 0.1}, box));  // inside
  EXPECT_TRUE(SegmentIntersectsBox({0, 0}, far1, box));        // one end inside
  EXPECT_TRUE(SegmentIntersectsBox(c[0], far1, box));          // touching a corner
  EXPECT_FALSE(SegmentIntersectsBox(far1, far2, box));         // beside
  EXPECT_FALSE(SegmentIntersectsBox({-5, 5}, {5, 5}, box));    // parallel outside
  EXPECT_TRUE(SegmentIntersectsBox(c[1], c[2], box));          // along a side
  EXPECT_FALSE(SegmentIntersectsBox({3, 3}, {3, 3}, box));     // a point outside
}

TEST(RelativeAngle, AsNuPlan) {
  EXPECT_NEAR(RelativeAngle(0, 0, 0, 5, 0), 0.0, 1e-12);
  EXPECT_NEAR(RelativeAngle(0, 0, 0, -5, 0), M_PI, 1e-12);
  EXPECT_NEAR(RelativeAngle(1, 1, M_PI / 2, 1, 3), 0.0, 1e-12);
  EXPECT_NEAR(RelativeAngle(0, 0, 0.2, 0, -4), M_PI / 2 + 0.2, 1e-12);
  EXPECT_TRUE(std::isnan(RelativeAngle(2, 3, 0.5, 2, 3)));  // coincident: neither ahead nor
  const Eigen::Vector2d rear = RearAxle(Box2{10, 5, M_PI / 2, 4.6, 1.85}, 1.4);
  EXPECT_NEAR(rear.x(), 10.0, 1e-12);
  EXPECT_NEAR(rear.y(), 3.6, 1e-12);
}

TEST(SceneGeometry, InIntersectionAndLaneEnds) {
  // Lane a up to x = 40, junction lane 40..53, lane b from 53, all on y = 0.
  Points2 a(2, 2), j(2, 2), b(2, 2);
  a << 0, 0, 40, 0;
  j << 40, 0, 53, 0;
  b << 53, 0, 300, 0;
  const SceneGeometry road(
      collision::DrivableArea({{{0, -1.75}, {300, -1.75}, {300, 1.75}, {0, 1.75}}}), {a, j, b},
      {false, true, false}, 1.75);
  EXPECT_FALSE(road.InIntersection(30, 0));
  EXPECT_TRUE(road.InIntersection(50, 0));  // on the extension of lane a, 10 m past its end
  EXPECT_FALSE(road.InIntersection(54, 0.5));
  EXPECT_TRUE(road.Areas(Box2{51.4, 0, 0, 4.6, 1.85}).in_intersection);
  EXPECT_FALSE(road.Areas(Box2{54.1, 0, 0, 4.6, 1.85}).multiple_lanes);
  EXPECT_THROW(road.InIntersection(kNan, 0), std::invalid_argument);
  const SceneGeometry bare(collision::DrivableArea({}), {}, {}, 1.75);
  EXPECT_FALSE(bare.InIntersection(0, 0));
}

TEST(ClassifyCollision, Kinds) {
  const auto p = Params();
  const Box2 ego{0, 0, 0, 4.5, 1.9};
  EXPECT_EQ(ClassifyCollision(ego, 0.0, Box2{4, 0, 0, 4.5, 1.9}, 5.0, p), kStoppedEgo);
  EXPECT_EQ(ClassifyCollision(ego, 5.0, Box2{4, 0, 0, 4.5, 1.9}, 0.0, p), kStoppedTrack);
  EXPECT_EQ(ClassifyCollision(ego, 5.0, Box2{-4, 0, 0, 4.5, 1.9}, 5.0, p), kActiveRear);
  EXPECT_EQ(ClassifyCollision(ego, 5.0, Box2{4, 0, 0, 4.5, 1.9}, 5.0, p), kActiveFront);
  EXPECT_EQ(ClassifyCollision(ego, 5.0, Box2{-1, 1.8, 0, 4.5, 1.9}, 5.0, p), kActiveLateral);
  // Behind the box centre but beside the rear axle (1.4 m behind it): lateral, not rear.
  const Box2 behind_right{-3.5, -1.775, 0, 4.5, 1.9};
  EXPECT_EQ(ClassifyCollision(ego, 5.0, behind_right, 5.0, p), kActiveLateral);
  auto from_centre = p;
  from_centre.rear_axle_to_center_m = 0.0;
  EXPECT_EQ(ClassifyCollision(ego, 5.0, behind_right, 5.0, from_centre), kActiveRear);
  // Front = the front edge itself (the segment between the front corners at x = 2.25): a car
  // beside the ego ending 1 cm short of it is lateral.
  EXPECT_EQ(ClassifyCollision(ego, 5.0, Box2{0.0, 1.8, 0, 4.48, 1.9}, 5.0, p), kActiveLateral);
  EXPECT_EQ(ClassifyCollision(ego, 5.0, Box2{0.02, 1.8, 0, 4.5, 1.9}, 5.0, p), kActiveFront);
  EXPECT_TRUE(IsAtFault(kActiveFront, false));
  EXPECT_TRUE(IsAtFault(kStoppedTrack, false));
  EXPECT_FALSE(IsAtFault(kActiveLateral, false));
  EXPECT_TRUE(IsAtFault(kActiveLateral, true));
  EXPECT_FALSE(IsAtFault(kActiveRear, true));
  EXPECT_NEAR(Bearing(ego, 0.0, 1.0), M_PI / 2, 1e-12);
  EXPECT_NEAR(Bearing(ego, -1.0, 0.0), M_PI, 1e-12);
}

}  // namespace
}  // namespace sng::pdm
