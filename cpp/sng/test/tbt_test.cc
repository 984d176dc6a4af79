#include "sng/tbt.h"

#include <algorithm>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "test_util.h"

namespace sng {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Route ThreeManeuvers() {
  return Route(test::StraightPoints(500, 5),
               {{100, Action::kEnterRoundabout, Hint::kTakeRoundaboutExit, 3},
                {180, Action::kTurnLeft, Hint::kNone, 0},
                {300, Action::kKeepRight, Hint::kEnterHighway, 0}});
}

// The same with the roundabout's exit as the world emits it (hint-only, at s = 140 m) and a
// turn-lane hint on the left turn.
Route WithRoundaboutExit() {
  return Route(test::StraightPoints(500, 5),
               {{100, Action::kEnterRoundabout, Hint::kTakeRoundaboutExit, 3},
                {140, Action::kNone, Hint::kTakeRoundaboutExit, 3},
                {180, Action::kTurnLeft, Hint::kEnterLeftTurnLane, 0},
                {300, Action::kKeepRight, Hint::kEnterHighway, 0}});
}

struct FieldsCase {
  double s, speed;
  Action current;
  double distance, time;
  Action next;
  Hint hint;
  int exit;
  Hint next_hint;
  int next_exit;
};

void ExpectFields(const Route& route, const std::vector<FieldsCase>& cases) {
  const SngParams params;
  for (const FieldsCase& c : cases) {
    SCOPED_TRACE("s=" + std::to_string(c.s) + " speed=" + std::to_string(c.speed));
    const Tbt tbt = ComputeTbt(route, c.s, c.speed, params);
    EXPECT_EQ(tbt.current_action, c.current);
    EXPECT_NEAR(tbt.distance_m, c.distance, 1e-12);
    EXPECT_NEAR(tbt.time_s, c.time, 1e-12);
    EXPECT_EQ(tbt.next_action, c.next);
    EXPECT_EQ(tbt.hint, c.hint);
    EXPECT_EQ(tbt.exit_number, c.exit);
    EXPECT_EQ(tbt.next_hint, c.next_hint);
    EXPECT_EQ(tbt.next_exit_number, c.next_exit);
  }
}

TEST(TbtTest, CurrentAndNextManeuverTable) {
  constexpr Hint kExit = Hint::kTakeRoundaboutExit;
  ExpectFields(
      ThreeManeuvers(),
      {
          {0, 10, Action::kEnterRoundabout, 100, 10, Action::kTurnLeft, kExit, 3, Hint::kNone, 0},
          {100, 10, Action::kEnterRoundabout, 0, 0, Action::kTurnLeft, kExit, 3, Hint::kNone, 0},
          // no exit maneuver on this route: past the entry the roundabout is not mentioned
          {100.5, 10, Action::kTurnLeft, 79.5, 7.95, Action::kKeepRight, Hint::kNone, 0,
           Hint::kEnterHighway, 0},
          {250, 20, Action::kKeepRight, 50, 2.5, Action::kNone, Hint::kEnterHighway, 0, Hint::kNone,
           0},
          {400, 5, Action::kNone, 100, 20, Action::kNone, Hint::kNone, 0, Hint::kNone, 0},  // end
          {600, 5, Action::kNone, 0, 0, Action::kNone, Hint::kNone, 0, Hint::kNone, 0},  // past it
          {-50, 10, Action::kEnterRoundabout, 100, 10, Action::kTurnLeft, kExit, 3, Hint::kNone,
           0},  // before start
          {0, 0, Action::kEnterRoundabout, 100, 100, Action::kTurnLeft, kExit, 3, Hint::kNone,
           0},  // standstill
          {0, -3, Action::kEnterRoundabout, 100, 100, Action::kTurnLeft, kExit, 3, Hint::kNone,
           0},  // reversing
      });
}

TEST(TbtTest, RoundaboutExitStaysCurrentUntilTaken) {
  constexpr Hint kExit = Hint::kTakeRoundaboutExit;
  constexpr Hint kLane = Hint::kEnterLeftTurnLane;
  ExpectFields(
      WithRoundaboutExit(),
      {
          // approaching: enter the roundabout (take the third exit); next is what follows the ring
          {0, 10, Action::kEnterRoundabout, 100, 10, Action::kTurnLeft, kExit, 3, kLane, 0},
          {100, 10, Action::kEnterRoundabout, 0, 0, Action::kTurnLeft, kExit, 3, kLane, 0},
          // on the ring: the exit, with the distance to it, until it is taken
          {100.5, 10, Action::kNone, 39.5, 3.95, Action::kTurnLeft, kExit, 3, kLane, 0},
          {139, 10, Action::kNone, 1, 0.1, Action::kTurnLeft, kExit, 3, kLane, 0},
          {140, 10, Action::kNone, 0, 0, Action::kTurnLeft, kExit, 3, kLane, 0},
          // out of the roundabout
          {140.5, 10, Action::kTurnLeft, 39.5, 3.95, Action::kKeepRight, kLane, 0,
           Hint::kEnterHighway, 0},
      });
}

TEST(TbtTest, RoutesCarryRoundaboutExitsOnly) {
  // the exit maneuver is valid route data; an exit number on another hint-only maneuver is not
  const auto pts = test::StraightPoints(100);
  EXPECT_TRUE(IsRoundaboutExit({40, Action::kNone, Hint::kTakeRoundaboutExit, 2}));
  EXPECT_FALSE(IsRoundaboutExit({40, Action::kEnterRoundabout, Hint::kTakeRoundaboutExit, 2}));
  EXPECT_FALSE(IsRoundaboutExit({40, Action::kNone, Hint::kEnterTunnel, 0}));
  EXPECT_NO_THROW(Route(pts, {{40, Action::kNone, Hint::kTakeRoundaboutExit, 2}}));
  EXPECT_THROW(Route(pts, {{40, Action::kNone, Hint::kMerge, 2}}), std::invalid_argument);
  EXPECT_THROW(Route(pts, {{40, Action::kTurnLeft, Hint::kTakeRoundaboutExit, 2}}),
               std::invalid_argument);
  EXPECT_THROW(Route(pts, {{40, Action::kNone, Hint::kTakeRoundaboutExit, 0}}),
               std::invalid_argument);
}

TEST(TbtTest, NoManeuversAndDuplicates) {
  const SngParams params;
  const Tbt none = ComputeTbt(Route(test::StraightPoints(80), {}), 30, 10, params);
  EXPECT_EQ(none.current_action, Action::kNone);
  EXPECT_DOUBLE_EQ(none.distance_m, 50);
  const Route dup(test::StraightPoints(80),
                  {{40, Action::kTurnRight, Hint::kNone, 0}, {40, Action::kUTurn, Hint::kNone, 0}});
  const Tbt t = ComputeTbt(dup, 30, 10, params);
  EXPECT_EQ(t.current_action, Action::kTurnRight);
  EXPECT_EQ(t.next_action, Action::kUTurn);
}

TEST(TbtTest, RejectsNonFiniteInput) {
  const Route route = ThreeManeuvers();
  const SngParams params;
  EXPECT_THROW(ComputeTbt(route, kNaN, 1, params), std::invalid_argument);
  try {
    ComputeTbt(route, 0, kNaN, params);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "speed_mps: nan is not finite");
  }
  SngParams bad;
  bad.speed_floor_mps = 0;
  EXPECT_THROW(ComputeTbt(route, 0, 1, bad), std::invalid_argument);
}

TEST(TbtTest, RoundingTable) {
  struct Case {
    double x;
    int expected;
  };
  for (const Case& c : std::vector<Case>{{0, 0},
                                         {0.4, 0},
                                         {0.5, 1},
                                         {9.4, 9},
                                         {9.5, 10},
                                         {12.4, 10},
                                         {12.5, 15},
                                         {35, 35},
                                         {97.4, 95},
                                         {97.5, 100},
                                         {124, 100},
                                         {125, 150},
                                         {974, 950},
                                         {975, 1000},
                                         {1249, 1000},
                                         {1250, 1500},
                                         {9749, 9500},
                                         {9750, 10000},
                                         {1e9, 10000}}) {
    EXPECT_EQ(RoundTbtNumber(c.x), c.expected) << c.x;
  }
  EXPECT_THROW(RoundTbtNumber(-1), std::invalid_argument);
  EXPECT_THROW(RoundTbtNumber(kNaN), std::invalid_argument);
}

TEST(TbtTest, TextTable) {
  constexpr Action kNone = Action::kNone;
  constexpr Hint kNoHint = Hint::kNone;
  constexpr Hint kExit = Hint::kTakeRoundaboutExit;
  struct Case {
    Tbt tbt;
    const char* text;
  };
  const std::vector<Case> cases = {
      // the paper's example (current: enter the roundabout; future: turn left; supplementary:
      // take the third exit; its summary "Enter the roundabout and take the third exit"): the
      // hint is joined to the maneuver it belongs to
      {{Action::kEnterRoundabout, 35, 4.2, Action::kTurnLeft, kExit, 3},
       "In 35 m (4 s), enter the roundabout and take the third exit. Then turn left."},
      {{Action::kTurnRight, 123, 61, kNone, kNoHint, 0}, "In 100 m (60 s), turn right."},
      // "Continue for" only when nothing is to be done ahead
      {{kNone, 2000, 100, kNone, kNoHint, 0}, "Continue for 2000 m (100 s)."},
      // a hint-only maneuver is said as what to do
      {{kNone, 400, 20, kNone, Hint::kEnterTunnel, 0}, "In 400 m (20 s), enter the tunnel."},
      {{kNone, 40, 4, Action::kTurnLeft, kExit, 3, Hint::kEnterLeftTurnLane, 0},
       "In 40 m (4 s), take the third exit. Then enter the left turn lane and turn left."},
      // the next maneuver's hint is said with it; the current's stays with the current
      {{Action::kKeepRight, 600, 30, Action::kStraight, Hint::kExitHighway, 0},
       "In 600 m (30 s), keep right and exit the highway. Then go straight."},
      {{Action::kTurnLeft, 80, 8, Action::kEnterRoundabout, kNoHint, 0, kExit, 2},
       "In 80 m (8 s), turn left. Then enter the roundabout and take the second exit."},
      {{Action::kTurnRight, 80, 8, Action::kKeepLeft, Hint::kEnterHighway, 0, Hint::kEnterTunnel,
        0},
       "In 80 m (8 s), turn right and enter the highway. Then keep left and enter the tunnel."},
      {{Action::kTurnRight, 80, 8, kNone, kNoHint, 0, Hint::kEnterRamp, 0},
       "In 80 m (8 s), turn right. Then take the ramp."},
      // closer than 1 s: "Now", not "(0 s)"
      // a turn lane is entered before the turn
      {{Action::kUTurn, 0, 0, Action::kKeepLeft, Hint::kEnterLeftTurnLane, 0},
       "Now, enter the left turn lane and make a U-turn. Then keep left."},
      {{Action::kTurnLeft, 9, 0.99, kNone, kNoHint, 0}, "Now, turn left."},
      {{Action::kTurnLeft, 10, 1.0, kNone, kNoHint, 0}, "In 10 m (1 s), turn left."},
      {{
           kNone,
           3,
           0.3,
           kNone,
           kNoHint,
           0,
           kNoHint,
           0,
       },
       "Continue for 3 m (0 s)."},
      {{kNone, 3, 0.3, Action::kTurnRight, kExit, 1}, "Now, take the first exit. Then turn right."},
  };
  for (const Case& c : cases) EXPECT_EQ(TbtText(c.tbt), c.text);
}

// The paper's pipeline example on a route, pose by pose: approaching the roundabout, on its
// ring, out of it, at the left turn.
TEST(TbtTest, PaperPipelineExampleAlongARoute) {
  const Route route = WithRoundaboutExit();
  const SngParams params;
  struct Case {
    double s, speed;
    const char* text;
  };
  const std::vector<Case> cases = {
      {65, 8.75,
       "In 35 m (4 s), enter the roundabout and take the third exit. Then enter the left turn "
       "lane and turn left."},
      {97, 8,
       "Now, enter the roundabout and take the third exit. Then enter the left turn lane "
       "and turn left."},
      {110, 6, "In 30 m (5 s), take the third exit. Then enter the left turn lane and turn left."},
      {150, 10,
       "In 30 m (3 s), enter the left turn lane and turn left. Then keep right and "
       "enter the highway."},
      {350, 10, "Continue for 150 m (15 s)."},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(TbtText(ComputeTbt(route, c.s, c.speed, params)), c.text) << c.s;
  }
}

TEST(TbtTest, TokensTable) {
  struct Case {
    const char* text;
    std::vector<std::string> tokens;
  };
  const std::vector<Case> cases = {
      {"", {}},
      {"   ", {}},
      {"In 35 m (4 s), turn left.",
       {"In", "35", "m", "(", "4", "s", ")", ",", "turn", "left", "."}},
      {"Hint: make a U-turn.", {"Hint", ":", "make", "a", "U-turn", "."}},
      {"Now, take the third exit.", {"Now", ",", "take", "the", "third", "exit", "."}},
      {"((x)).", {"(", "(", "x", ")", ")", "."}},
      {"a  b\tc", {"a", "b", "c"}},
  };
  for (const Case& c : cases) EXPECT_EQ(TbtTokens(c.text), c.tokens) << c.text;
}

TEST(TbtTest, VocabularyIsExactlyWhatTextsProduce) {
  // Every combination of actions, hints and exits for the current and the next maneuver, at
  // 4 s and "now", with every rounded number.
  const std::vector<std::string> vocab = TbtVocabulary();
  const std::set<std::string> vocab_set(vocab.begin(), vocab.end());
  EXPECT_TRUE(std::is_sorted(vocab.begin(), vocab.end()));
  EXPECT_EQ(vocab_set.size(), vocab.size());
  std::vector<std::pair<Hint, int>> hints;  // (hint, exit) pairs
  for (int h = 1; h <= 9; ++h) {
    if (static_cast<Hint>(h) == Hint::kTakeRoundaboutExit) {
      for (int e = 1; e <= kMaxRoundaboutExit; ++e) {
        hints.emplace_back(Hint::kTakeRoundaboutExit, e);
      }
    } else {
      hints.emplace_back(static_cast<Hint>(h), 0);
    }
  }
  std::set<std::string> seen;
  size_t longest = 0;
  for (int a = 1; a <= 8; ++a) {
    for (int b = 1; b <= 8; ++b) {
      for (const auto& [h, e] : hints) {
        for (const auto& [nh, ne] : hints) {
          for (double time_s : {4.0, 0.5}) {
            const Tbt tbt{static_cast<Action>(a), 35, time_s, static_cast<Action>(b), h, e, nh, ne};
            const std::vector<std::string> tokens = TbtTokens(TbtText(tbt));
            longest = std::max(longest, tokens.size());
            seen.insert(tokens.begin(), tokens.end());
          }
        }
      }
    }
  }
  for (double x = 0; x <= 10500; x += 0.5) {
    for (Action a : {Action::kNone, Action::kTurnLeft}) {
      const Tbt tbt{a, x, x, Action::kNone, Hint::kNone, 0};
      for (const std::string& t : TbtTokens(TbtText(tbt))) seen.insert(t);
    }
  }
  EXPECT_EQ(seen, vocab_set);
  EXPECT_EQ(vocab.size(), 108u);  // 65 numbers + 43 words and marks (README "TBT text")
  // the longest sentence fits the tiny preset's 32 text tokens with BOS and EOS
  EXPECT_LE(longest, 30u);
  EXPECT_GE(longest, 28u);
}

}  // namespace
}  // namespace sng
