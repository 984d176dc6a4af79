#include "collision/drivable_area.h"

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sng::collision {
namespace {

using V = Eigen::Vector2d;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A 100 m x 7 m straight road along +x, and a square junction patch overlapping its end.
std::vector<V> Road() { return {V(0, -3.5), V(100, -3.5), V(100, 3.5), V(0, 3.5)}; }
std::vector<V> Junction() { return {V(95, -20), V(115, -20), V(115, 20), V(95, 20)}; }

TEST(DrivableAreaTest, EmptyAreaContainsNothing) {
  const DrivableArea area({});
  EXPECT_EQ(area.num_polygons(), 0u);
  EXPECT_FALSE(area.Contains(V(0, 0)));
  EXPECT_FALSE(area.ContainsBox(Box2{0, 0, 0, 4, 2}));
}

TEST(DrivableAreaTest, PointsTable) {
  const DrivableArea area({Road(), Junction()});
  struct Case {
    V p;
    bool inside;
  };
  const std::vector<Case> cases = {
      {V(50, 0), true},    {V(50, 3.5), true},  // on the boundary counts as inside
      {V(50, 3.6), false}, {V(-0.1, 0), false}, {V(105, 15), true}, {V(120, 0), false},
  };
  for (const auto& c : cases) EXPECT_EQ(area.Contains(c.p), c.inside) << c.p.transpose();
  EXPECT_THROW(area.Contains(V(kNaN, 0)), std::invalid_argument);
}

TEST(DrivableAreaTest, BoxCornersAcrossUnion) {
  const DrivableArea area({Road(), Junction()});
  EXPECT_TRUE(area.ContainsBox(Box2{50, 0, 0, 4.5, 1.9}));
  // Straddling the road/junction seam: every corner is in one of the two polygons.
  EXPECT_TRUE(area.ContainsBox(Box2{96, 0, 0, 4.5, 1.9}));
  // Ego 2.8 m left of the centre: its left corners (y = 3.75) are off the road.
  const auto corners = area.CornersInside(Box2{50, 2.8, 0, 4.5, 1.9});
  EXPECT_FALSE(corners[0]);
  EXPECT_FALSE(corners[1]);
  EXPECT_TRUE(corners[2]);
  EXPECT_TRUE(corners[3]);
  EXPECT_FALSE(area.ContainsBox(Box2{50, 2.8, 0, 4.5, 1.9}));
  EXPECT_THROW(area.ContainsBox(Box2{50, 0, 0, 0, 1.9}), std::invalid_argument);
}

TEST(DrivableAreaTest, ClosingVertexAndOrientation) {
  auto closed = Road();
  closed.push_back(closed.front());
  const auto road = Road();
  std::vector<V> clockwise(road.rbegin(), road.rend());
  for (const auto& poly : {closed, clockwise}) {
    const DrivableArea area({poly});
    EXPECT_TRUE(area.Contains(V(10, 1)));
    EXPECT_FALSE(area.Contains(V(10, 5)));
  }
}

TEST(DrivableAreaTest, RejectsBadPolygons) {
  try {
    DrivableArea({Road(), {V(0, 0), V(1, 1)}});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("polygons[1] must have at least 3"), std::string::npos);
  }
  // A duplicate point that closes a triangle leaves only 2 distinct vertices.
  EXPECT_THROW(DrivableArea({{V(0, 0), V(1, 0), V(0, 0)}}), std::invalid_argument);
  try {
    DrivableArea({{V(0, 0), V(kNaN, 0), V(1, 1)}});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("polygons[0][1] must be finite"), std::string::npos);
  }
}

}  // namespace
}  // namespace sng::collision
