#include "features/counterfactual.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace sng {
namespace features {
namespace {

TEST(CounterfactualTest, NamesRoundTrip) {
  for (Counterfactual c :
       {Counterfactual::kNone, Counterfactual::kMirror, Counterfactual::kMirrorPath,
        Counterfactual::kMirrorText, Counterfactual::kSwapCommand}) {
    EXPECT_EQ(ParseCounterfactual(CounterfactualName(c)), c);
  }
  try {
    ParseCounterfactual("flip");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'flip'"), std::string::npos) << e.what();
  }
}

TEST(CounterfactualTest, MirrorTables) {
  struct ActionCase {
    Action in, out;
  };
  for (const ActionCase& c :
       std::vector<ActionCase>{{Action::kTurnLeft, Action::kTurnRight},
                               {Action::kTurnRight, Action::kTurnLeft},
                               {Action::kKeepLeft, Action::kKeepRight},
                               {Action::kKeepRight, Action::kKeepLeft},
                               {Action::kStraight, Action::kStraight},
                               {Action::kUTurn, Action::kUTurn},
                               {Action::kNone, Action::kNone},
                               {Action::kEnterRoundabout, Action::kEnterRoundabout}}) {
    EXPECT_EQ(MirrorAction(c.in), c.out);
    EXPECT_EQ(MirrorAction(MirrorAction(c.in)), c.in);
  }
  for (int h = 1; h <= 9; ++h) {
    const Hint hint = static_cast<Hint>(h);
    const Hint want = hint == Hint::kEnterLeftTurnLane    ? Hint::kEnterRightTurnLane
                      : hint == Hint::kEnterRightTurnLane ? Hint::kEnterLeftTurnLane
                                                          : hint;
    EXPECT_EQ(MirrorHint(hint), want) << h;
  }
  EXPECT_EQ(MirrorCommand(Command::kLeft), Command::kRight);
  EXPECT_EQ(MirrorCommand(Command::kRight), Command::kLeft);
  EXPECT_EQ(MirrorCommand(Command::kForward), Command::kForward);
  EXPECT_EQ(MirrorCommand(Command::kUnknown), Command::kUnknown);
}

TEST(CounterfactualTest, MirroredTbtIsReRenderedByTheGrammar) {
  struct Case {
    Tbt tbt;
    const char* mirrored;
  };
  const std::vector<Case> cases = {
      {{Action::kTurnLeft, 80, 8, Action::kKeepRight, Hint::kEnterLeftTurnLane, 0},
       "In 80 m (8 s), enter the right turn lane and turn right. Then keep left."},
      // roundabout: entry and exit number kept, the maneuver after it mirrored
      {{Action::kEnterRoundabout, 35, 4, Action::kTurnLeft, Hint::kTakeRoundaboutExit, 3},
       "In 35 m (4 s), enter the roundabout and take the third exit. Then turn right."},
      {{Action::kNone, 20, 3, Action::kTurnRight, Hint::kTakeRoundaboutExit, 2,
        Hint::kEnterRightTurnLane, 0},
       "In 20 m (3 s), take the second exit. Then enter the left turn lane and turn left."},
      {{Action::kNone, 300, 30, Action::kNone, Hint::kNone, 0}, "Continue for 300 m (30 s)."},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(TbtText(MirrorTbt(c.tbt)), c.mirrored);
    const Tbt twice = MirrorTbt(MirrorTbt(c.tbt));
    EXPECT_EQ(TbtText(twice), TbtText(c.tbt));
  }
}

Sng LeftTurnSng() {
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i <= 40; ++i) pts.emplace_back(i, 0.0);
  for (int i = 1; i <= 60; ++i) pts.emplace_back(40.0, i);
  const Route route(pts, {{40, Action::kTurnLeft, Hint::kNone, 0}});
  SngParams params;
  return ComputeSng(route, Pose2{30, 0, 0}, 5, std::nullopt, params);
}

TEST(CounterfactualTest, EachOptionChangesOnlyItsPart) {
  const Sng base = LeftTurnSng();
  ASSERT_EQ(base.command, Command::kLeft);
  ASSERT_EQ(base.text, "In 10 m (2 s), turn left.");
  ASSERT_GT(base.path.points.back().y(), 5.0);
  struct Case {
    Counterfactual c;
    bool path, text, command;
  };
  for (const Case& k : std::vector<Case>{{Counterfactual::kNone, false, false, false},
                                         {Counterfactual::kMirror, true, true, true},
                                         {Counterfactual::kMirrorPath, true, false, false},
                                         {Counterfactual::kMirrorText, false, true, false},
                                         {Counterfactual::kSwapCommand, false, false, true}}) {
    SCOPED_TRACE(CounterfactualName(k.c));
    Sng s = base;
    ApplyCounterfactual(k.c, &s);
    for (size_t i = 0; i < s.path.points.size(); ++i) {
      EXPECT_EQ(s.path.points[i].x(), base.path.points[i].x());
      EXPECT_EQ(s.path.points[i].y(), k.path ? -base.path.points[i].y() : base.path.points[i].y());
    }
    EXPECT_EQ(s.path.mask, base.path.mask);
    EXPECT_EQ(s.text, k.text ? "In 10 m (2 s), turn right." : base.text);
    EXPECT_EQ(s.tbt.current_action, k.text ? Action::kTurnRight : Action::kTurnLeft);
    EXPECT_EQ(s.command, k.command ? Command::kRight : Command::kLeft);
    EXPECT_EQ(s.localization.s, base.localization.s);
    EXPECT_EQ(s.localization.lateral_offset, base.localization.lateral_offset);
  }
}

}  // namespace
}  // namespace features
}  // namespace sng
