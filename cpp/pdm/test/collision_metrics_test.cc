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
       {Track(30.0, 0.0, 0.0), Track(30.0, 0.0, 0.0)}, {false, false}, v, 0.0, 0.0, 26},
      {"other lane: clear", {Track(30.0, 3.5, 0.0)}, {false}, v, 1.0, 1.0, -1},
      {"touching at step 0: ignored", {Track(2.0, 0.0, v)}, {false}, v, 1.0, 1.0, -1},
      {"NaN poses: absent", {absent}, {false}, v, 1.0, 1.0, -1},
      // NC: a rear hit is not the ego's fault. TTC: the faster object overtakes the ego's 0.9 s
      // constant-velocity projection before it touches the ego, and is ahead of it then.
      {"faster from behind: rear, not at fault", {Track(-12.0, 0.0, 16.0)}, {false}, v, 1.0,
       0.0, -1},
      {"slower ahead in the other lane, cutting nothing", {Track(20.0, 3.5, 5.0)}, {false}, v,
       1.0, 1.0, -1},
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
  EXPECT_THROW(scorer.Score({Track(0.0, 0.0, 1.0)},
                            Eigen::MatrixXd::Constant(1, kSteps, kNan)),
               std::invalid_argument);
  auto bad = Track(0.0, 0.0, 1.0);
  bad[2].length = 0.0;
  EXPECT_THROW(CollisionScorer(Road(), {bad}, Eigen::MatrixXd::Zero(1, kSteps), {false},
                               Params()),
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

TEST(ClassifyCollision, Kinds) {
  const auto p = Params();
  const Box2 ego{0, 0, 0, 4.5, 1.9};
  EXPECT_EQ(ClassifyCollision(ego, 0.0, Box2{4, 0, 0, 4.5, 1.9}, 5.0, p), kStoppedEgo);
  EXPECT_EQ(ClassifyCollision(ego, 5.0, Box2{4, 0, 0, 4.5, 1.9}, 0.0, p), kStoppedTrack);
  EXPECT_EQ(ClassifyCollision(ego, 5.0, Box2{-4, 0, 0, 4.5, 1.9}, 5.0, p), kActiveRear);
  EXPECT_EQ(ClassifyCollision(ego, 5.0, Box2{4, 0, 0, 4.5, 1.9}, 5.0, p), kActiveFront);
  EXPECT_EQ(ClassifyCollision(ego, 5.0, Box2{-1, 1.8, 0, 4.5, 1.9}, 5.0, p), kActiveLateral);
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
