#pragma once

// Turn-by-turn (TBT) information: the next maneuver ahead with its distance and time, the
// maneuver after it and the supplementary hint, as fields and as one sentence from a finite,
// documented grammar (README "TBT text").

#include <string>
#include <vector>

#include "sng/maneuver.h"
#include "sng/route.h"
#include "sng/sng_params.h"

namespace sng {

struct Tbt {
  Action current_action = Action::kNone;  // next maneuver at or ahead of s; kNone if none
  double distance_m = 0.0;                // [m] to it (to the route end if none)
  double time_s = 0.0;                    // [s] distance_m / max(speed, speed floor)
  Action next_action = Action::kNone;     // the maneuver after the current one; kNone if none
  Hint hint = Hint::kNone;                // hint of the current maneuver
  int exit_number = 0;                    // [-] roundabout exit of the current maneuver, 0 if none
};

// The current maneuver is the first with maneuver.s >= s (s clamped to [0, length]). With no
// maneuver ahead: current and next kNone, hint kNone, distance to the route end. Throws
// std::invalid_argument on non-finite s or speed_mps, or bad params. A negative speed (reversing)
// counts as standstill: time uses the speed floor.
Tbt ComputeTbt(const Route& route, double s, double speed_mps, const SngParams& params);

// Rounds a distance [m] or time [s] for the text, so the vocabulary is finite:
// x < 10 -> nearest 1; < 100 -> nearest 5; < 1000 -> nearest 50; otherwise nearest 500, at most
// 10000 (10000 reads "10000 or more"). Throws std::invalid_argument unless x is finite and >= 0.
int RoundTbtNumber(double x);

// The one TBT sentence, e.g. "In 35 m (4 s), enter the roundabout. Then turn left. Hint: take
// the third exit." Throws std::invalid_argument naming the field of an invalid `tbt`
// (tbt.current_action kUnknown, a negative distance, exit_number out of range, ...).
std::string TbtText(const Tbt& tbt);

// The documented pre-tokenisation of a TBT sentence: split on whitespace, then split each
// leading "(" and each trailing ")", ",", ".", ":" into a token of its own.
// "In 35 m (4 s), turn left." -> In | 35 | m | ( | 4 | s | ) | , | turn | left | .
std::vector<std::string> TbtTokens(const std::string& text);

// Every token TbtTokens(TbtText(tbt)) can produce, for any valid tbt; sorted, unique.
std::vector<std::string> TbtVocabulary();

// Text pieces (exposed for the vocabulary and tests): "turn left", "enter the tunnel",
// "third". Throw std::invalid_argument for kUnknown / out-of-range values.
std::string ActionPhrase(Action action);
std::string HintPhrase(Hint hint, int exit_number);
std::string Ordinal(int n);

}  // namespace sng
