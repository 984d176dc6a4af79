#include "sng/command.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "test_util.h"

namespace sng {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(CommandTest, ThresholdTable) {
  const Route route(test::StraightPoints(100), {});
  struct Case {
    double y;
    Command expected;
  };
  for (const Case& c : std::vector<Case>{{0, Command::kForward},
                                         {1.99, Command::kForward},
                                         {2.0, Command::kLeft},
                                         {5, Command::kLeft},
                                         {-1.99, Command::kForward},
                                         {-2.0, Command::kRight},
                                         {-8, Command::kRight}}) {
    // The ego beside the route at -y: the route point 20 m ahead lies at y in the ego frame.
    EXPECT_EQ(DrivingCommand(route, {40, -c.y, 0}, 40), c.expected) << "y=" << c.y;
    // Rotating the ego by 90 degrees left moves that point to its right.
    const Command turned = DrivingCommand(route, {40, 0, M_PI / 2}, 40);
    EXPECT_EQ(turned, Command::kRight);
  }
}

TEST(CommandTest, RouteEndAndBadInput) {
  const Route route(test::StraightPoints(30), {});
  EXPECT_EQ(DrivingCommand(route, {25, 0, 0}, 25), Command::kForward);  // 5 m left: end point
  EXPECT_EQ(DrivingCommand(route, {30, 0, 0}, 30), Command::kUnknown);  // nothing ahead
  EXPECT_EQ(DrivingCommand(route, {31, 0, 0}, 31), Command::kUnknown);
  // A lateral offset of the ego reads as a command too (as in NAVSIM).
  EXPECT_EQ(DrivingCommand(route, {0, -3, 0}, 0), Command::kLeft);
  EXPECT_THROW(DrivingCommand(route, {kNaN, 0, 0}, 0), std::invalid_argument);
  EXPECT_THROW(DrivingCommand(route, {0, 0, 0}, kNaN), std::invalid_argument);
}

}  // namespace
}  // namespace sng
