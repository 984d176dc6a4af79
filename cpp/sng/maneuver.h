#pragma once

// Navigation vocabulary shared by the route, TBT and the LCM contract: the paper's 8 actions, the
// project's 9 supplementary hints and the NAVSIM driving command. Integer values equal the LCM
// constants maneuver_t.ACTION_*, maneuver_t.HINT_* and sng_t.COMMAND_*.

#include <cstdint>
#include <string>

namespace sng {

// What the driver has to do at a maneuver point. kUnknown marks invalid data.
enum class Action : int8_t {
  kUnknown = 0,
  kNone = 1,
  kStraight = 2,
  kTurnLeft = 3,
  kTurnRight = 4,
  kUTurn = 5,
  kKeepLeft = 6,
  kKeepRight = 7,
  kEnterRoundabout = 8,
};

// Supplementary action that disambiguates a maneuver. kUnknown marks invalid data.
enum class Hint : int8_t {
  kUnknown = 0,
  kNone = 1,
  kEnterHighway = 2,
  kExitHighway = 3,
  kEnterTunnel = 4,
  kEnterLeftTurnLane = 5,
  kEnterRightTurnLane = 6,
  kTakeRoundaboutExit = 7,  // uses Maneuver::exit_number
  kMerge = 8,
  kEnterRamp = 9,
};

// NAVSIM driving command, one-hot order (left, forward, right, unknown).
enum class Command : int8_t {
  kLeft = 0,
  kForward = 1,
  kRight = 2,
  kUnknown = 3,
};

inline constexpr int kMaxRoundaboutExit = 12;  // [-] largest exit number the TBT text can name

// One maneuver at arc length s along a route.
struct Maneuver {
  double s = 0.0;                 // [m] arc length along the route centerline
  Action action = Action::kNone;  // what to do there
  Hint hint = Hint::kNone;        // supplementary action
  int exit_number = 0;            // [-] 1-based roundabout exit, 0 if none
};

// Identifiers for logs and error messages ("turn_left", "enter_tunnel", "forward").
std::string ActionName(Action action);
std::string HintName(Hint hint);
std::string CommandName(Command command);

// Integer -> enum with range check; throws std::invalid_argument naming `field` and the value.
Action ActionFromInt(int value, const std::string& field);
Hint HintFromInt(int value, const std::string& field);
Command CommandFromInt(int value, const std::string& field);

}  // namespace sng
