#include "features/counterfactual.h"

#include <stdexcept>

namespace sng {
namespace features {

Counterfactual ParseCounterfactual(const std::string& name) {
  if (name == "none") return Counterfactual::kNone;
  if (name == "mirror") return Counterfactual::kMirror;
  if (name == "mirror_path") return Counterfactual::kMirrorPath;
  if (name == "mirror_text") return Counterfactual::kMirrorText;
  if (name == "swap_command") return Counterfactual::kSwapCommand;
  throw std::invalid_argument(
      "counterfactual: expected 'none', 'mirror', 'mirror_path', "
      "'mirror_text' or 'swap_command', got '" +
      name + "'");
}

std::string CounterfactualName(Counterfactual counterfactual) {
  switch (counterfactual) {
    case Counterfactual::kNone: return "none";
    case Counterfactual::kMirror: return "mirror";
    case Counterfactual::kMirrorPath: return "mirror_path";
    case Counterfactual::kMirrorText: return "mirror_text";
    case Counterfactual::kSwapCommand: return "swap_command";
  }
  throw std::invalid_argument("counterfactual: unknown value " +
                              std::to_string(static_cast<int>(counterfactual)));
}

Action MirrorAction(Action action) {
  switch (action) {
    case Action::kTurnLeft: return Action::kTurnRight;
    case Action::kTurnRight: return Action::kTurnLeft;
    case Action::kKeepLeft: return Action::kKeepRight;
    case Action::kKeepRight: return Action::kKeepLeft;
    default: return action;
  }
}

Hint MirrorHint(Hint hint) {
  switch (hint) {
    case Hint::kEnterLeftTurnLane: return Hint::kEnterRightTurnLane;
    case Hint::kEnterRightTurnLane: return Hint::kEnterLeftTurnLane;
    default: return hint;
  }
}

Command MirrorCommand(Command command) {
  switch (command) {
    case Command::kLeft: return Command::kRight;
    case Command::kRight: return Command::kLeft;
    default: return command;
  }
}

Tbt MirrorTbt(const Tbt& tbt) {
  Tbt m = tbt;
  m.current_action = MirrorAction(tbt.current_action);
  m.next_action = MirrorAction(tbt.next_action);
  m.hint = MirrorHint(tbt.hint);
  m.next_hint = MirrorHint(tbt.next_hint);
  return m;
}

NavigationPath MirrorPath(const NavigationPath& path) {
  NavigationPath m = path;
  for (Eigen::Vector2d& p : m.points) p.y() = -p.y();
  return m;
}

void ApplyCounterfactual(Counterfactual counterfactual, Sng* sng) {
  const bool path =
      counterfactual == Counterfactual::kMirror || counterfactual == Counterfactual::kMirrorPath;
  const bool text =
      counterfactual == Counterfactual::kMirror || counterfactual == Counterfactual::kMirrorText;
  const bool command =
      counterfactual == Counterfactual::kMirror || counterfactual == Counterfactual::kSwapCommand;
  if (path) sng->path = MirrorPath(sng->path);
  if (text) {
    sng->tbt = MirrorTbt(sng->tbt);
    sng->text = TbtText(sng->tbt);
  }
  if (command) sng->command = MirrorCommand(sng->command);
}

}  // namespace features
}  // namespace sng
