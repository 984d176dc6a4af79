#include "sng/tbt.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>

#include "sng/check.h"

namespace sng {

namespace {

constexpr int kMaxTbtNumber = 10000;

}  // namespace

std::string ActionPhrase(Action action) {
  switch (action) {
    case Action::kNone: return "continue";
    case Action::kStraight: return "go straight";
    case Action::kTurnLeft: return "turn left";
    case Action::kTurnRight: return "turn right";
    case Action::kUTurn: return "make a U-turn";
    case Action::kKeepLeft: return "keep left";
    case Action::kKeepRight: return "keep right";
    case Action::kEnterRoundabout: return "enter the roundabout";
    case Action::kUnknown: break;
  }
  throw std::invalid_argument("action: " + std::to_string(static_cast<int>(action)) +
                              " has no phrase (valid: 1..8)");
}

std::string Ordinal(int n) {
  static const char* const kOrdinals[] = {"first", "second", "third",    "fourth",
                                          "fifth", "sixth",  "seventh",  "eighth",
                                          "ninth", "tenth",  "eleventh", "twelfth"};
  static_assert(sizeof(kOrdinals) / sizeof(kOrdinals[0]) == kMaxRoundaboutExit);
  if (n < 1 || n > kMaxRoundaboutExit) {
    throw std::invalid_argument("exit_number: " + std::to_string(n) + " is not in [1, " +
                                std::to_string(kMaxRoundaboutExit) + "]");
  }
  return kOrdinals[n - 1];
}

std::string HintPhrase(Hint hint, int exit_number) {
  switch (hint) {
    case Hint::kNone: return "";
    case Hint::kEnterHighway: return "enter the highway";
    case Hint::kExitHighway: return "exit the highway";
    case Hint::kEnterTunnel: return "enter the tunnel";
    case Hint::kEnterLeftTurnLane: return "enter the left turn lane";
    case Hint::kEnterRightTurnLane: return "enter the right turn lane";
    case Hint::kTakeRoundaboutExit: return "take the " + Ordinal(exit_number) + " exit";
    case Hint::kMerge: return "merge";
    case Hint::kEnterRamp: return "take the ramp";
    case Hint::kUnknown: break;
  }
  throw std::invalid_argument("hint: " + std::to_string(static_cast<int>(hint)) +
                              " has no phrase (valid: 1..9)");
}

bool IsRoundaboutExit(const Maneuver& maneuver) {
  return maneuver.action == Action::kNone && maneuver.hint == Hint::kTakeRoundaboutExit &&
         maneuver.exit_number >= 1;
}

Tbt ComputeTbt(const Route& route, double s, double speed_mps, const SngParams& params) {
  CheckFinite(s, "s");
  CheckFinite(speed_mps, "speed_mps");
  params.Validate();
  const double sc = std::clamp(s, 0.0, route.length());
  const auto& maneuvers = route.maneuvers();
  const std::size_t k = route.FirstManeuverAtOrAfter(sc);
  Tbt tbt;
  if (k < maneuvers.size()) {
    const Maneuver& m = maneuvers[k];
    tbt.current_action = m.action;
    tbt.distance_m = m.s - sc;
    tbt.hint = m.hint;
    tbt.exit_number = m.exit_number;
    std::size_t j = k + 1;
    // the roundabout's exit is part of entering it (the entry's hint says which exit)
    if (m.action == Action::kEnterRoundabout && j < maneuvers.size() &&
        IsRoundaboutExit(maneuvers[j])) {
      ++j;
    }
    if (j < maneuvers.size()) {
      tbt.next_action = maneuvers[j].action;
      tbt.next_hint = maneuvers[j].hint;
      tbt.next_exit_number = maneuvers[j].exit_number;
    }
  } else {
    tbt.distance_m = route.length() - sc;
  }
  tbt.time_s = tbt.distance_m / std::max(speed_mps, params.speed_floor_mps);
  return tbt;
}

int RoundTbtNumber(double x) {
  CheckNonNegative(x, "x");
  if (x < 10.0) return static_cast<int>(std::lround(x));
  if (x < 100.0) return 5 * static_cast<int>(std::lround(x / 5.0));
  if (x < 1000.0) return 50 * static_cast<int>(std::lround(x / 50.0));
  if (x >= kMaxTbtNumber) return kMaxTbtNumber;
  return std::min(kMaxTbtNumber, 500 * static_cast<int>(std::lround(x / 500.0)));
}

namespace {

void CheckAction(Action action, const char* field) {
  const int v = static_cast<int>(action);
  if (v < 1 || v > 8) {
    throw std::invalid_argument(std::string(field) + ": " + std::to_string(v) +
                                " is not a known action in [1, 8]");
  }
}

void CheckHint(Hint hint, int exit_number, const char* hint_field, const char* exit_field) {
  const int v = static_cast<int>(hint);
  if (v < 1 || v > 9) {
    throw std::invalid_argument(std::string(hint_field) + ": " + std::to_string(v) +
                                " is not a known hint in [1, 9]");
  }
  if (exit_number < 0 || exit_number > kMaxRoundaboutExit ||
      (hint == Hint::kTakeRoundaboutExit && exit_number == 0)) {
    throw std::invalid_argument(std::string(exit_field) + ": " + std::to_string(exit_number) +
                                " is not valid for hint " + HintName(hint));
  }
}

}  // namespace

std::string TbtText(const Tbt& tbt) {
  CheckAction(tbt.current_action, "tbt.current_action");
  CheckAction(tbt.next_action, "tbt.next_action");
  CheckHint(tbt.hint, tbt.exit_number, "tbt.hint", "tbt.exit_number");
  CheckHint(tbt.next_hint, tbt.next_exit_number, "tbt.next_hint", "tbt.next_exit_number");
  CheckNonNegative(tbt.distance_m, "tbt.distance_m");
  CheckNonNegative(tbt.time_s, "tbt.time_s");
  std::string text;
  text.reserve(112);
  // One maneuver with its own hint, in the order the driver does them: a turn lane is entered
  // before the turn, every other hint happens at or after the action; hint-only: the hint.
  auto maneuver = [&text](Action action, Hint hint, int exit_number) {
    if (action == Action::kNone) {
      text += HintPhrase(hint, exit_number);
    } else if (hint == Hint::kNone) {
      text += ActionPhrase(action);
    } else if (hint == Hint::kEnterLeftTurnLane || hint == Hint::kEnterRightTurnLane) {
      text += HintPhrase(hint, exit_number);
      text += " and ";
      text += ActionPhrase(action);
    } else {
      text += ActionPhrase(action);
      text += " and ";
      text += HintPhrase(hint, exit_number);
    }
    text += '.';
  };
  if (tbt.current_action == Action::kNone && tbt.hint == Hint::kNone) {
    // nothing to do ahead: the road to the route end
    text += "Continue for ";
    text += std::to_string(RoundTbtNumber(tbt.distance_m));
    text += " m (";
    text += std::to_string(RoundTbtNumber(tbt.time_s));
    text += " s).";
  } else {
    if (tbt.time_s < kTbtNowS) {
      text += "Now, ";
    } else {
      text += "In ";
      text += std::to_string(RoundTbtNumber(tbt.distance_m));
      text += " m (";
      text += std::to_string(RoundTbtNumber(tbt.time_s));
      text += " s), ";
    }
    maneuver(tbt.current_action, tbt.hint, tbt.exit_number);
  }
  if (tbt.next_action != Action::kNone || tbt.next_hint != Hint::kNone) {
    text += " Then ";
    maneuver(tbt.next_action, tbt.next_hint, tbt.next_exit_number);
  }
  return text;
}

std::vector<std::string> TbtTokens(const std::string& text) {
  const auto is_alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  const auto is_digit = [](char c) { return c >= '0' && c <= '9'; };
  const auto is_alnum = [&](char c) { return is_alpha(c) || is_digit(c); };
  const auto is_space = [](char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r';
  };
  std::vector<std::string> tokens;
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const char c = text[i];
    const auto u = static_cast<unsigned char>(c);
    if (is_space(c)) {
      ++i;
      continue;
    }
    if (u >= 0x80 || u < 0x20 || u == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof(hex), "0x%02x", u);
      throw std::invalid_argument("text: byte " + std::to_string(i) + " (" + hex + ") is " +
                                  (u >= 0x80 ? "not ASCII" : "a control character") +
                                  " (the text rule takes printable ASCII and whitespace)");
    }
    std::size_t j = i + 1;
    if (is_alpha(c)) {
      while (j < n && is_alnum(text[j])) ++j;
      while (j + 1 < n && text[j] == '-' && is_alpha(text[j + 1])) {
        j += 2;
        while (j < n && is_alnum(text[j])) ++j;
      }
    } else if (is_digit(c)) {
      while (j < n && is_digit(text[j])) ++j;
      if (j + 1 < n && text[j] == '.' && is_digit(text[j + 1])) {
        j += 2;
        while (j < n && is_digit(text[j])) ++j;
      }
    }
    tokens.push_back(text.substr(i, j - i));
    i = j;
  }
  return tokens;
}

std::vector<std::string> TbtVocabulary() {
  std::set<std::string> words;
  auto add = [&words](const std::string& piece) {
    for (std::string& t : TbtTokens(piece)) words.insert(std::move(t));
  };
  // kNone never appears as a phrase: current kNone reads "Continue for" or its hint, next kNone
  // is omitted or its hint.
  add("In m (s), Now, Continue for . Then and");
  for (int a = 2; a <= 8; ++a) add(ActionPhrase(static_cast<Action>(a)));
  for (int h = 2; h <= 9; ++h) {
    if (static_cast<Hint>(h) != Hint::kTakeRoundaboutExit) add(HintPhrase(static_cast<Hint>(h), 0));
  }
  for (int e = 1; e <= kMaxRoundaboutExit; ++e) add(HintPhrase(Hint::kTakeRoundaboutExit, e));
  for (int x = 0; x <= 10; ++x) add(std::to_string(x));
  for (int x = 15; x < 100; x += 5) add(std::to_string(x));
  for (int x = 100; x < 1000; x += 50) add(std::to_string(x));
  for (int x = 1000; x <= kMaxTbtNumber; x += 500) add(std::to_string(x));
  return {words.begin(), words.end()};
}

}  // namespace sng
