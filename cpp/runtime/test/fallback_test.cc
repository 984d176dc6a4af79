#include "runtime/fallback.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace sng {
namespace runtime {
namespace {

const std::vector<double> kTimes = {0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0};

TEST(FallbackTest, BrakingDistanceStopsAtStandstill) {
  EXPECT_DOUBLE_EQ(BrakingDistance(10, 5, 1), 7.5);
  EXPECT_DOUBLE_EQ(BrakingDistance(10, 5, 2), 10);
  EXPECT_DOUBLE_EQ(BrakingDistance(10, 5, 9), 10);
  EXPECT_DOUBLE_EQ(BrakingDistance(-3, 5, 1), 0);
}

TEST(FallbackTest, EmptyPathBrakesStraightAhead) {
  const auto out = BrakeAlongPath({}, 8.0, 4.0, kTimes);
  ASSERT_EQ(out.size(), kTimes.size());
  for (size_t k = 0; k < out.size(); ++k) {
    EXPECT_DOUBLE_EQ(out[k].x, BrakingDistance(8, 4, kTimes[k]));
    EXPECT_DOUBLE_EQ(out[k].y, 0);
    EXPECT_DOUBLE_EQ(out[k].t, kTimes[k]);
  }
  EXPECT_DOUBLE_EQ(out.back().x, 8.0);
}

TEST(FallbackTest, FollowsAnLShapedPath) {
  // One corner: 5 m east, then north.
  const std::vector<TimedPose> path = {
      {5, 0, 0, 0.5}, {5, 5, M_PI / 2, 1.0}, {5, 20, M_PI / 2, 1.5}};
  const auto out = BrakeAlongPath(path, 10.0, 2.0, {1.0});  // 9 m along the path
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 5.0, 1e-12);
  EXPECT_NEAR(out[0].y, 4.0, 1e-12);
  EXPECT_NEAR(out[0].yaw, 0.8 * M_PI / 2, 1e-12);
}

TEST(FallbackTest, OnePointAndDuplicatePointsAndPastTheEnd) {
  const std::vector<TimedPose> one = {{2, 0, 0, 0.5}};
  const auto a = BrakeAlongPath(one, 10.0, 1.0, {1.0});  // 9.5 m: 7.5 m past the end
  EXPECT_NEAR(a[0].x, 9.5, 1e-12);
  const std::vector<TimedPose> dup = {{2, 0, 0, 0.5}, {2, 0, 0, 1.0}, {4, 0, 0, 1.5}};
  const auto b = BrakeAlongPath(dup, 3.0, 3.0, {1.0});  // 1.5 m
  EXPECT_NEAR(b[0].x, 1.5, 1e-12);
  const auto c = BrakeAlongPath(dup, 10.0, 1.0, {1.0});  // past the end, last heading east
  EXPECT_NEAR(c[0].x, 9.5, 1e-12);
  EXPECT_NEAR(c[0].y, 0.0, 1e-12);
}

TEST(FallbackTest, NonFiniteInputThrows) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(BrakeAlongPath({}, nan, 3.0, kTimes), std::invalid_argument);
  EXPECT_THROW(BrakeAlongPath({}, 3.0, 0.0, kTimes), std::invalid_argument);
  EXPECT_THROW(BrakeAlongPath({{nan, 0, 0, 0.5}}, 3.0, 3.0, kTimes), std::invalid_argument);
  EXPECT_THROW(BrakeAlongPath({}, 3.0, 3.0, {nan}), std::invalid_argument);
  EXPECT_TRUE(BrakeAlongPath({}, 3.0, 3.0, {}).empty());
}

}  // namespace
}  // namespace runtime
}  // namespace sng
