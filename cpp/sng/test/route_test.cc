#include "sng/route.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "test_util.h"

namespace sng {
namespace {

using V = Eigen::Vector2d;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct BadRouteCase {
  const char* name;
  std::vector<V> points;
  std::vector<Maneuver> maneuvers;
  const char* message;  // expected prefix of what()
};

TEST(RouteTest, RejectsBadInputNamingTheField) {
  const std::vector<V> line = {V(0, 0), V(10, 0)};
  const std::vector<BadRouteCase> cases = {
      {"empty", {}, {}, "points: a route needs at least 2 distinct points, got 0"},
      {"one point", {V(1, 2)}, {}, "points: a route needs at least 2 distinct points, got 1"},
      {"all duplicates", {V(1, 2), V(1, 2), V(1, 2)}, {}, "points: a route needs at least 2"},
      {"nan x", {V(0, 0), V(kNaN, 0)}, {}, "points[1].x: nan is not finite"},
      {"inf y", {V(0, kInf), V(1, 0)}, {}, "points[0].y: inf is not finite"},
      {"maneuver nan s",
       line,
       {{kNaN, Action::kTurnLeft, Hint::kNone, 0}},
       "maneuvers[0].s: nan is not finite"},
      {"maneuver inf s",
       line,
       {{kInf, Action::kTurnLeft, Hint::kNone, 0}},
       "maneuvers[0].s: inf is not finite"},
      {"maneuver past end",
       line,
       {{10.5, Action::kTurnLeft, Hint::kNone, 0}},
       "maneuvers[0].s: 10.5 is outside the route"},
      {"maneuver before start",
       line,
       {{-1.0, Action::kTurnLeft, Hint::kNone, 0}},
       "maneuvers[0].s: -1 is outside the route"},
      {"unknown action", line, {{1, Action::kUnknown, Hint::kNone, 0}}, "maneuvers[0].action: 0"},
      {"unknown hint", line, {{1, Action::kTurnLeft, Hint::kUnknown, 0}}, "maneuvers[0].hint: 0"},
      {"bad action value",
       line,
       {{1, static_cast<Action>(9), Hint::kNone, 0}},
       "maneuvers[0].action: 9"},
      {"exit without roundabout",
       line,
       {{1, Action::kTurnLeft, Hint::kNone, 2}},
       "maneuvers[0].exit_number: 2 given for action turn_left"},
      {"exit too large",
       line,
       {{1, Action::kEnterRoundabout, Hint::kNone, 13}},
       "maneuvers[0].exit_number: 13 is not in [0, 12]"},
      {"negative exit",
       line,
       {{1, Action::kEnterRoundabout, Hint::kNone, -1}},
       "maneuvers[0].exit_number: -1"},
      {"take exit without number",
       line,
       {{1, Action::kTurnLeft, Hint::kNone, 0},
        {2, Action::kEnterRoundabout, Hint::kTakeRoundaboutExit, 0}},
       "maneuvers[1].exit_number: 0 with hint take_roundabout_exit"},
  };
  for (const BadRouteCase& c : cases) {
    SCOPED_TRACE(c.name);
    try {
      Route route(c.points, c.maneuvers);
      ADD_FAILURE() << "no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(c.message, 0), 0u) << e.what();
    }
  }
}

TEST(RouteTest, MergesDuplicateAndZeroLengthPoints) {
  const Route route({V(0, 0), V(0, 0), V(3, 4), V(3, 4 + 1e-9), V(3, 4), V(6, 8)}, {});
  ASSERT_EQ(route.points().size(), 3u);
  EXPECT_DOUBLE_EQ(route.length(), 10.0);
  EXPECT_DOUBLE_EQ(route.cumulative_s()[1], 5.0);
  EXPECT_EQ(route.num_segments(), 2);
}

TEST(RouteTest, TwoPointsIsTheSmallestRoute) {
  const Route route({V(1, 1), V(1, 3)}, {});
  EXPECT_DOUBLE_EQ(route.length(), 2.0);
  EXPECT_NEAR(route.YawAt(1.0), M_PI / 2, 1e-15);
  EXPECT_TRUE(route.PointAt(1.0).isApprox(V(1, 2)));
}

TEST(RouteTest, PointAtInterpolatesAndClamps) {
  const Route route({V(0, 0), V(10, 0), V(10, 10)}, {});
  struct Case {
    double s;
    V expected;
  };
  for (const Case& c : std::vector<Case>{{-5, V(0, 0)},
                                         {0, V(0, 0)},
                                         {2.5, V(2.5, 0)},
                                         {10, V(10, 0)},
                                         {15, V(10, 5)},
                                         {20, V(10, 10)},
                                         {99, V(10, 10)}}) {
    EXPECT_TRUE(route.PointAt(c.s).isApprox(c.expected, 1e-12)) << "s=" << c.s;
  }
  EXPECT_EQ(route.SegmentAt(10.0), 1);  // a vertex belongs to the segment starting there
  EXPECT_EQ(route.SegmentAt(20.0), 1);  // the end belongs to the last segment
  EXPECT_TRUE(route.TangentAt(5).isApprox(V(1, 0)));
  EXPECT_TRUE(route.TangentAt(15).isApprox(V(0, 1)));
  EXPECT_THROW(route.PointAt(kNaN), std::invalid_argument);
}

TEST(RouteTest, SortsManeuversStablyAndClampsSlack) {
  const Route route(test::StraightPoints(100), {{50, Action::kTurnLeft, Hint::kNone, 0},
                                                {20, Action::kKeepRight, Hint::kEnterRamp, 0},
                                                {50, Action::kTurnRight, Hint::kNone, 0},
                                                {100.0005, Action::kNone, Hint::kNone, 0}});
  const auto& m = route.maneuvers();
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m[0].action, Action::kKeepRight);
  EXPECT_EQ(m[1].action, Action::kTurnLeft);  // duplicates keep their order
  EXPECT_EQ(m[2].action, Action::kTurnRight);
  EXPECT_DOUBLE_EQ(m[3].s, 100.0);
  EXPECT_EQ(route.FirstManeuverAtOrAfter(0), 0u);
  EXPECT_EQ(route.FirstManeuverAtOrAfter(20), 0u);
  EXPECT_EQ(route.FirstManeuverAtOrAfter(20.1), 1u);
  EXPECT_EQ(route.FirstManeuverAtOrAfter(100.1), 4u);
}

TEST(RouteTest, EnumIntConversionsAreChecked) {
  EXPECT_EQ(ActionFromInt(8, "a"), Action::kEnterRoundabout);
  EXPECT_EQ(HintFromInt(9, "h"), Hint::kEnterRamp);
  EXPECT_EQ(CommandFromInt(3, "c"), Command::kUnknown);
  EXPECT_THROW(ActionFromInt(-1, "a"), std::invalid_argument);
  EXPECT_THROW(HintFromInt(10, "h"), std::invalid_argument);
  EXPECT_THROW(CommandFromInt(4, "c"), std::invalid_argument);
  EXPECT_EQ(ActionName(Action::kUTurn), "u_turn");
  EXPECT_EQ(HintName(Hint::kEnterLeftTurnLane), "enter_left_turn_lane");
  EXPECT_EQ(CommandName(Command::kRight), "right");
}

}  // namespace
}  // namespace sng
