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

TEST(TbtTest, CurrentAndNextManeuverTable) {
  const Route route = ThreeManeuvers();
  const SngParams params;
  struct Case {
    double s, speed;
    Action current;
    double distance, time;
    Action next;
    Hint hint;
    int exit;
  };
  const std::vector<Case> cases = {
      {0, 10, Action::kEnterRoundabout, 100, 10, Action::kTurnLeft, Hint::kTakeRoundaboutExit, 3},
      {100, 10, Action::kEnterRoundabout, 0, 0, Action::kTurnLeft, Hint::kTakeRoundaboutExit, 3},
      {100.5, 10, Action::kTurnLeft, 79.5, 7.95, Action::kKeepRight, Hint::kNone, 0},
      {250, 20, Action::kKeepRight, 50, 2.5, Action::kNone, Hint::kEnterHighway, 0},
      {400, 5, Action::kNone, 100, 20, Action::kNone, Hint::kNone, 0},        // route end
      {600, 5, Action::kNone, 0, 0, Action::kNone, Hint::kNone, 0},           // past the end
      {-50, 10, Action::kEnterRoundabout, 100, 10, Action::kTurnLeft,        // before start
       Hint::kTakeRoundaboutExit, 3},
      {0, 0, Action::kEnterRoundabout, 100, 100, Action::kTurnLeft,          // standstill
       Hint::kTakeRoundaboutExit, 3},
      {0, -3, Action::kEnterRoundabout, 100, 100, Action::kTurnLeft,         // reversing
       Hint::kTakeRoundaboutExit, 3},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("s=" + std::to_string(c.s) + " speed=" + std::to_string(c.speed));
    const Tbt tbt = ComputeTbt(route, c.s, c.speed, params);
    EXPECT_EQ(tbt.current_action, c.current);
    EXPECT_NEAR(tbt.distance_m, c.distance, 1e-12);
    EXPECT_NEAR(tbt.time_s, c.time, 1e-12);
    EXPECT_EQ(tbt.next_action, c.next);
    EXPECT_EQ(tbt.hint, c.hint);
    EXPECT_EQ(tbt.exit_number, c.exit);
  }
}

TEST(TbtTest, NoManeuversAndDuplicates) {
  const SngParams params;
  const Tbt none = ComputeTbt(Route(test::StraightPoints(80), {}), 30, 10, params);
  EXPECT_EQ(none.current_action, Action::kNone);
  EXPECT_DOUBLE_EQ(none.distance_m, 50);
  const Route dup(test::StraightPoints(80), {{40, Action::kTurnRight, Hint::kNone, 0},
                                             {40, Action::kUTurn, Hint::kNone, 0}});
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
  for (const Case& c : std::vector<Case>{{0, 0},       {0.4, 0},     {0.5, 1},     {9.4, 9},
                                         {9.5, 10},    {12.4, 10},   {12.5, 15},   {35, 35},
                                         {97.4, 95},   {97.5, 100},  {124, 100},   {125, 150},
                                         {974, 950},   {975, 1000},  {1249, 1000}, {1250, 1500},
                                         {9749, 9500}, {9750, 10000}, {1e9, 10000}}) {
    EXPECT_EQ(RoundTbtNumber(c.x), c.expected) << c.x;
  }
  EXPECT_THROW(RoundTbtNumber(-1), std::invalid_argument);
  EXPECT_THROW(RoundTbtNumber(kNaN), std::invalid_argument);
}

TEST(TbtTest, TextTable) {
  struct Case {
    Tbt tbt;
    const char* text;
  };
  const std::vector<Case> cases = {
      {{Action::kEnterRoundabout, 35, 4.2, Action::kTurnLeft, Hint::kTakeRoundaboutExit, 3},
       "In 35 m (4 s), enter the roundabout. Then turn left. Hint: take the third exit."},
      {{Action::kTurnRight, 123, 61, Action::kNone, Hint::kNone, 0},
       "In 100 m (60 s), turn right."},
      {{Action::kNone, 2000, 100, Action::kNone, Hint::kNone, 0},
       "Continue for 2000 m (100 s)."},
      {{Action::kNone, 400, 20, Action::kNone, Hint::kEnterTunnel, 0},
       "Continue for 400 m (20 s). Hint: enter the tunnel."},
      {{Action::kUTurn, 0, 0, Action::kKeepLeft, Hint::kEnterLeftTurnLane, 0},
       "In 0 m (0 s), make a U-turn. Then keep left. Hint: enter the left turn lane."},
      {{Action::kKeepRight, 600, 30, Action::kStraight, Hint::kExitHighway, 0},
       "In 600 m (30 s), keep right. Then go straight. Hint: exit the highway."},
  };
  for (const Case& c : cases) EXPECT_EQ(TbtText(c.tbt), c.text);
}

TEST(TbtTest, TextRejectsInvalidTbt) {
  struct Case {
    Tbt tbt;
    const char* message;
  };
  const std::vector<Case> cases = {
      {{Action::kUnknown, 1, 1, Action::kNone, Hint::kNone, 0}, "tbt.current_action: 0"},
      {{Action::kNone, 1, 1, Action::kUnknown, Hint::kNone, 0}, "tbt.next_action: 0"},
      {{Action::kNone, 1, 1, Action::kNone, Hint::kUnknown, 0}, "tbt.hint: 0"},
      {{Action::kNone, 1, 1, Action::kNone, Hint::kTakeRoundaboutExit, 0}, "tbt.exit_number: 0"},
      {{Action::kNone, 1, 1, Action::kNone, Hint::kNone, 13}, "tbt.exit_number: 13"},
      {{Action::kNone, -1, 1, Action::kNone, Hint::kNone, 0}, "tbt.distance_m: -1"},
      {{Action::kNone, kNaN, 1, Action::kNone, Hint::kNone, 0}, "tbt.distance_m: nan"},
      {{Action::kNone, 1, kNaN, Action::kNone, Hint::kNone, 0}, "tbt.time_s: nan"},
  };
  for (const Case& c : cases) {
    try {
      TbtText(c.tbt);
      ADD_FAILURE() << c.message;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(c.message, 0), 0u) << e.what();
    }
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
      {"((x)).", {"(", "(", "x", ")", ")", "."}},
      {"a  b\tc", {"a", "b", "c"}},
  };
  for (const Case& c : cases) EXPECT_EQ(TbtTokens(c.text), c.tokens) << c.text;
}

TEST(TbtTest, VocabularyIsExactlyWhatTextsProduce) {
  // Every combination of actions, hints and exits, with every rounded number.
  const std::vector<std::string> vocab = TbtVocabulary();
  const std::set<std::string> vocab_set(vocab.begin(), vocab.end());
  EXPECT_TRUE(std::is_sorted(vocab.begin(), vocab.end()));
  EXPECT_EQ(vocab_set.size(), vocab.size());
  std::set<std::string> seen;
  std::vector<double> numbers;
  for (double x = 0; x <= 10500; x += 0.5) numbers.push_back(x);
  for (int a = 1; a <= 8; ++a) {
    for (int b = 1; b <= 8; ++b) {
      for (int h = 1; h <= 9; ++h) {
        const bool take_exit = static_cast<Hint>(h) == Hint::kTakeRoundaboutExit;
        const int exits = take_exit ? kMaxRoundaboutExit : 0;
        for (int e = (exits ? 1 : 0); e <= exits; ++e) {
          const Tbt tbt{static_cast<Action>(a), 35, 4, static_cast<Action>(b),
                        static_cast<Hint>(h), e};
          for (const std::string& t : TbtTokens(TbtText(tbt))) seen.insert(t);
        }
      }
    }
  }
  for (double x : numbers) {
    const Tbt tbt{Action::kTurnLeft, x, x, Action::kNone, Hint::kNone, 0};
    for (const std::string& t : TbtTokens(TbtText(tbt))) seen.insert(t);
  }
  EXPECT_EQ(seen, vocab_set);
  EXPECT_EQ(vocab.size(), 108u);  // 65 numbers + 43 words and marks (README "TBT text")
}

}  // namespace
}  // namespace sng
