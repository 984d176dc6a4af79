// Counterfactual navigation: the same scene with the navigation mirrored or swapped, for the
// navigation-responsiveness metric (does the plan follow the navigation, or the road?).
//
// - kMirror: the path mirrored (ego y -> -y), the TBT mirrored at the Tbt level (MirrorTbt) and
//   re-rendered by the grammar, the command left <-> right;
// - kMirrorPath / kMirrorText: only the path / only the TBT (fields and text);
// - kSwapCommand: only the command.
// Localisation is never changed. Roundabouts: "enter the roundabout" and its exit number stay as
// they are (a ring driven the other way has no exit with the same number to the same road), so
// on a roundabout the mirrored text differs only in the left/right words of other maneuvers.
#pragma once

#include <string>

#include "sng/sng.h"

namespace sng {
namespace features {

enum class Counterfactual { kNone, kMirror, kMirrorPath, kMirrorText, kSwapCommand };

// "none" | "mirror" | "mirror_path" | "mirror_text" | "swap_command"; throws
// std::invalid_argument naming the value.
Counterfactual ParseCounterfactual(const std::string& name);
std::string CounterfactualName(Counterfactual counterfactual);

// turn left <-> turn right, keep left <-> keep right; every other action unchanged.
Action MirrorAction(Action action);
// enter the left turn lane <-> enter the right turn lane; every other hint unchanged.
Hint MirrorHint(Hint hint);
// left <-> right; forward and unknown unchanged.
Command MirrorCommand(Command command);
// Both actions and both hints mirrored; distance, time and exit numbers unchanged.
Tbt MirrorTbt(const Tbt& tbt);
// Every point's ego y negated; mask and spacing unchanged.
NavigationPath MirrorPath(const NavigationPath& path);

// Applies the counterfactual to an SNG in place (text re-rendered with TbtText when the TBT is
// mirrored).
void ApplyCounterfactual(Counterfactual counterfactual, Sng* sng);

}  // namespace features
}  // namespace sng
