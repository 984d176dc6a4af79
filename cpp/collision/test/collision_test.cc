#include "collision/collision.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sng::collision {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

Box2 Car(double x, double y, double yaw = 0.0) { return Box2{x, y, yaw, 4.0, 2.0}; }

struct OverlapCase {
  const char* name;
  Box2 a;
  Box2 b;
  bool overlap;
};

TEST(BoxesOverlapTest, Table) {
  const std::vector<OverlapCase> cases = {
      {"same box (duplicate)", Car(0, 0), Car(0, 0), true},
      {"nose to tail with 1 mm gap", Car(0, 0), Car(4.001, 0), false},
      {"nose to tail 1 mm overlap", Car(0, 0), Car(3.999, 0), true},
      {"side by side 1 mm gap", Car(0, 0), Car(0, 2.001), false},
      {"side by side 1 mm overlap", Car(0, 0), Car(0, 1.999), true},
      {"far apart", Car(0, 0), Car(100, 50), false},
      // Rotated 45 deg: its corner reaches 2.12 m along x; a box at 3.1 m (half length 2 => near
      // edge 1.1) overlaps it, one at 4.2 m (near edge 2.2) does not.
      {"rotated corner touches", Car(0, 0, kPi / 4), Box2{3.1, 0, 0, 4, 0.2}, true},
      {"rotated corner misses", Car(0, 0, kPi / 4), Box2{4.2, 0, 0, 4, 0.2}, false},
      // Within bounding circles but separated by the diagonal: SAT needs the rotated axis.
      {"circles overlap, boxes do not", Box2{0, 0, kPi / 4, 4, 0.5},
       Box2{1.6, -1.6, kPi / 4, 4, 0.5}, false},
      {"small inside large", Box2{0, 0, 0.3, 20, 20}, Box2{1, 1, 1.0, 0.1, 0.1}, true},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(BoxesOverlap(c.a, c.b), c.overlap) << c.name;
    EXPECT_EQ(BoxesOverlap(c.b, c.a), c.overlap) << c.name << " (swapped)";
  }
}

TEST(BoxesOverlapTest, RejectsBadBoxesNamingFieldAndValue) {
  struct Bad {
    Box2 box;
    std::string message;
  };
  const std::vector<Bad> bad = {
      {Box2{kNaN, 0, 0, 4, 2}, "a.x must be finite, got nan"},
      {Box2{0, kNaN, 0, 4, 2}, "a.y must be finite"},
      {Box2{0, 0, kNaN, 4, 2}, "a.yaw must be finite"},
      {Box2{0, 0, 0, 0, 2}, "a.length must be finite and > 0, got 0"},
      {Box2{0, 0, 0, 4, -1}, "a.width must be finite and > 0, got -1"},
      {Box2{0, 0, 0, std::numeric_limits<double>::infinity(), 2}, "a.length"},
  };
  for (const auto& c : bad) {
    try {
      BoxesOverlap(c.box, Car(0, 0));
      FAIL() << "no throw for " << c.message;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(BoxesOverlap(Car(0, 0), Box2{0, 0, 0, 4, 0}), std::invalid_argument);
}

TEST(BoxCornersTest, OrderAndPositions) {
  const auto c = BoxCorners(Box2{1, 2, kPi / 2, 4, 2});
  // Facing +y: front-left is (1 - 1, 2 + 2).
  EXPECT_NEAR(c[0].x(), 0.0, 1e-12);
  EXPECT_NEAR(c[0].y(), 4.0, 1e-12);
  EXPECT_NEAR(c[1].x(), 0.0, 1e-12);  // rear-left
  EXPECT_NEAR(c[1].y(), 0.0, 1e-12);
  EXPECT_NEAR(c[2].x(), 2.0, 1e-12);  // rear-right
  EXPECT_NEAR(c[3].y(), 4.0, 1e-12);  // front-right
}

std::vector<Box2> EgoDrivingAlongX(int steps, double step_m) {
  std::vector<Box2> ego;
  for (int t = 0; t < steps; ++t) ego.push_back(Car(t * step_m, 0));
  return ego;
}

TEST(FirstCollisionTest, EmptyInputs) {
  EXPECT_FALSE(FirstCollision({}, {}).has_value());
  EXPECT_FALSE(FirstCollision(EgoDrivingAlongX(5, 1.0), {}).has_value());
  EXPECT_TRUE(CollisionMatrix({}, {}).empty());
}

TEST(FirstCollisionTest, OneStepOneObject) {
  const auto hit = FirstCollision({Car(0, 0)}, {{Car(1, 0)}});
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->step, 0);
  EXPECT_EQ(hit->object, 0);
  EXPECT_FALSE(FirstCollision({Car(0, 0)}, {{Car(10, 0)}}).has_value());
}

TEST(FirstCollisionTest, EarliestStepThenLowestObject) {
  // Ego moves 2 m a step towards a stopped car at x = 20.5 (contact once ego x > 16.5, step 9)
  // and a duplicate of it (object 2); object 0 stays clear on the side.
  const auto ego = EgoDrivingAlongX(15, 2.0);
  const std::vector<Box2> clear(15, Car(0, 10));
  const std::vector<Box2> stopped(15, Car(20.5, 0));
  const auto hit = FirstCollision(ego, {clear, stopped, stopped});
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->step, 9);
  EXPECT_EQ(hit->object, 1);
  const auto m = CollisionMatrix(ego, {clear, stopped, stopped});
  ASSERT_EQ(m.size(), 15u);
  EXPECT_FALSE(m[8][1]);
  EXPECT_TRUE(m[9][1]);
  EXPECT_TRUE(m[9][2]);
  for (const auto& row : m) EXPECT_FALSE(row[0]);
}

TEST(FirstCollisionTest, NaNObjectPoseIsAbsent) {
  std::vector<Box2> object(3, Car(0, 0));
  object[0].x = kNaN;
  object[1].yaw = kNaN;
  const auto hit = FirstCollision(EgoDrivingAlongX(3, 0.0), {object});
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->step, 2);
}

TEST(FirstCollisionTest, RejectsBadInputs) {
  const auto ego = EgoDrivingAlongX(3, 1.0);
  try {
    FirstCollision(ego, {std::vector<Box2>(2, Car(0, 0))});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("objects_per_step[0] must have 3 steps"),
              std::string::npos)
        << e.what();
  }
  auto bad_ego = ego;
  bad_ego[1].y = kNaN;
  try {
    FirstCollision(bad_ego, {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ego_per_step[1].y"), std::string::npos) << e.what();
  }
  std::vector<Box2> flat(3, Car(0, 0));
  flat[2].width = 0.0;
  EXPECT_THROW(FirstCollision(ego, {flat}), std::invalid_argument);
}

}  // namespace
}  // namespace sng::collision
