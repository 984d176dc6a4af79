#include "sng/maneuver.h"

#include <stdexcept>

namespace sng {

std::string ActionName(Action action) {
  switch (action) {
    case Action::kUnknown: return "unknown";
    case Action::kNone: return "none";
    case Action::kStraight: return "straight";
    case Action::kTurnLeft: return "turn_left";
    case Action::kTurnRight: return "turn_right";
    case Action::kUTurn: return "u_turn";
    case Action::kKeepLeft: return "keep_left";
    case Action::kKeepRight: return "keep_right";
    case Action::kEnterRoundabout: return "enter_roundabout";
  }
  return "invalid(" + std::to_string(static_cast<int>(action)) + ")";
}

std::string HintName(Hint hint) {
  switch (hint) {
    case Hint::kUnknown: return "unknown";
    case Hint::kNone: return "none";
    case Hint::kEnterHighway: return "enter_highway";
    case Hint::kExitHighway: return "exit_highway";
    case Hint::kEnterTunnel: return "enter_tunnel";
    case Hint::kEnterLeftTurnLane: return "enter_left_turn_lane";
    case Hint::kEnterRightTurnLane: return "enter_right_turn_lane";
    case Hint::kTakeRoundaboutExit: return "take_roundabout_exit";
    case Hint::kMerge: return "merge";
    case Hint::kEnterRamp: return "enter_ramp";
  }
  return "invalid(" + std::to_string(static_cast<int>(hint)) + ")";
}

std::string CommandName(Command command) {
  switch (command) {
    case Command::kLeft: return "left";
    case Command::kForward: return "forward";
    case Command::kRight: return "right";
    case Command::kUnknown: return "unknown";
  }
  return "invalid(" + std::to_string(static_cast<int>(command)) + ")";
}

namespace {
void CheckRange(int value, int lo, int hi, const std::string& field) {
  if (value < lo || value > hi) {
    throw std::invalid_argument(field + ": " + std::to_string(value) + " is not in [" +
                                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}
}  // namespace

Action ActionFromInt(int value, const std::string& field) {
  CheckRange(value, 0, 8, field);
  return static_cast<Action>(value);
}

Hint HintFromInt(int value, const std::string& field) {
  CheckRange(value, 0, 9, field);
  return static_cast<Hint>(value);
}

Command CommandFromInt(int value, const std::string& field) {
  CheckRange(value, 0, 3, field);
  return static_cast<Command>(value);
}

}  // namespace sng
