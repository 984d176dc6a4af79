#pragma once

// Turn-by-turn (TBT) information as a driver hears it: the next maneuver ahead with its distance
// and time and its supplementary hint, the maneuver after it with its own hint, as fields and as
// one sentence from a finite, documented grammar (README "TBT text").

#include <string>
#include <vector>

#include "sng/maneuver.h"
#include "sng/route.h"
#include "sng/sng_params.h"

namespace sng {

struct Tbt {
  Action current_action = Action::kNone;  // next maneuver at or ahead of s; kNone if none or
                                          // a hint-only maneuver (e.g. a roundabout exit)
  double distance_m = 0.0;                // [m] to it (to the route end if none)
  double time_s = 0.0;                    // [s] distance_m / max(speed, speed floor)
  Action next_action = Action::kNone;     // the maneuver after the current one; kNone if none
  Hint hint = Hint::kNone;                // hint of the current maneuver
  int exit_number = 0;                    // [-] roundabout exit of the current maneuver, 0 if none
  Hint next_hint = Hint::kNone;           // hint of the next maneuver
  int next_exit_number = 0;               // [-] roundabout exit of the next maneuver, 0 if none
};

// [s] a maneuver closer than this (in time) reads "Now, ..." instead of "In D m (T s), ...".
inline constexpr double kTbtNowS = 1.0;

// A roundabout exit as a route carries it: a hint-only maneuver (action kNone, hint
// kTakeRoundaboutExit, exit_number >= 1) at the arc length where the route leaves the ring.
bool IsRoundaboutExit(const Maneuver& maneuver);

// The current maneuver is the first with maneuver.s >= s (s clamped to [0, length]). Inside a
// roundabout that is its exit maneuver (when the route carries one): "take the third exit" with
// the distance to the exit stays current until the exit is taken. The next maneuver is the one
// after the current; after an enter-roundabout it skips that roundabout's exit maneuver (the
// exit is said by the entry's hint), so the next is what follows the roundabout. With no
// maneuver ahead: current and next kNone, hints kNone, distance to the route end. Throws
// std::invalid_argument on non-finite s or speed_mps, or bad params. A negative speed
// (reversing) counts as standstill: time uses the speed floor.
Tbt ComputeTbt(const Route& route, double s, double speed_mps, const SngParams& params);

// Rounds a distance [m] or time [s] for the text, so the vocabulary is finite:
// x < 10 -> nearest 1; < 100 -> nearest 5; < 1000 -> nearest 50; otherwise nearest 500, at most
// 10000 (10000 reads "10000 or more"). Throws std::invalid_argument unless x is finite and >= 0.
int RoundTbtNumber(double x);

// The one TBT sentence, e.g. "In 35 m (4 s), enter the roundabout and take the third exit. Then
// turn left." (README "TBT text": each hint is joined to the maneuver it belongs to; a hint-only
// maneuver is said as its hint; a maneuver closer than kTbtNowS reads "Now, ..."). Throws
// std::invalid_argument naming the field of an invalid `tbt` (tbt.current_action kUnknown, a
// negative distance, exit_number out of range, ...).
std::string TbtText(const Tbt& tbt);

// The project's one pre-tokenisation rule for text: TBT sentences and free text (SNG-QA answers)
// alike, so that training and the runtime cut every text the same way (README "Tokens"; the
// feature library's TokenEncoder rule kTextRule calls this function). The text must be ASCII:
// whitespace [ \t\n\v\f\r] separates and is dropped; a word is a letter followed by letters
// and digits, with a hyphen inside when a letter follows it ("U-turn", "left-turn"); a number is
// digits with an optional fraction of a "." and digits ("35", "2.5"); every other printable
// character is a token of its own ("(", ")", ",", ".", ":", "-", "/"). Case is kept.
// "In 35 m (4 s), turn left." -> In | 35 | m | ( | 4 | s | ) | , | turn | left | .
// "(2.5, -0.3)" -> ( | 2.5 | , | - | 0.3 | )
// Throws std::invalid_argument "text: byte I ..." for a non-ASCII byte or a control character.
std::vector<std::string> TbtTokens(const std::string& text);

// Every token TbtTokens(TbtText(tbt)) can produce, for any valid tbt; sorted, unique.
std::vector<std::string> TbtVocabulary();

// Text pieces (exposed for the vocabulary and tests): "turn left", "enter the tunnel",
// "third". Throw std::invalid_argument for kUnknown / out-of-range values.
std::string ActionPhrase(Action action);
std::string HintPhrase(Hint hint, int exit_number);
std::string Ordinal(int n);

}  // namespace sng
