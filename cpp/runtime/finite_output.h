// The last guard before publishing: no non-finite number leaves the planner. Plan() runs it on
// every output, whatever path made it (model, fallback braking, invalid-input braking).
#pragma once

#include <string>

#include "runtime/planner.h"

namespace sng {
namespace runtime {

// The first non-finite number of the plan (origin, poses) or of the SNG when sng_valid, as
// "poses[3].x = inf" / "sng.path[7].y = nan"; empty when every number is finite.
std::string FirstNonFinitePlan(const PlannerOutput& out);
std::string FirstNonFiniteSng(const PlannerOutput& out);

// Makes `out` finite: a plan with a non-finite number is dropped (no poses, origin 0, valid =
// false; a plan that was valid gets STATUS_MODEL_ERROR), an SNG with one is marked invalid (and
// the plan with it), and the reason says what was dropped and why. Returns true when it changed
// anything.
bool MakeOutputFinite(PlannerOutput* out);

}  // namespace runtime
}  // namespace sng
