"""Seeded corruptions of valid answers, for measuring the validator (``benchmarks/qa_validator.py``,
``tests/test_qa_validate.py``): each makes one claim clearly false against the ground truth.

Categories (the issue's): ``wrong_side`` (one left <-> right of a maneuver, a vehicle's side or
the ego's lane), ``phantom`` (a vehicle, lead vehicle or traffic light that is not there),
``wrong_light`` (another colour for the ego's light), ``decision_vs_trajectory`` (a speed decision
the expert's future clearly contradicts, or the other turn direction), ``wrong_exit`` (another
roundabout exit number).

"Clearly false" is decided here from the ground truth with wide margins, independently of the
validator's code: a flipped side only where no vehicle is on that side at that distance, a
flipped maneuver only when neither the current nor the next SNG maneuver is the flipped one, a
speed decision only against a future that is far from it (moving at >= 3 m/s throughout for
"stop", standing for "speed up", ...). ``corrupt`` returns None when a sample offers no such
corruption of that category.
"""

from __future__ import annotations

import random

from sng.models.tokenizer import detokenize, pre_tokenize
from sng.qa import phrases as P
from sng.qa.facts import (
    A_KEEP_LEFT,
    A_KEEP_RIGHT,
    A_LEFT,
    A_RIGHT,
    H_LEFT_LANE,
    H_RIGHT_LANE,
    LIGHT_STATES,
    SceneFacts,
)
from sng.qa.parse import _scan, split_parts

CATEGORIES = ("wrong_side", "phantom", "wrong_light", "decision_vs_trajectory", "wrong_exit")
_FLIP = {"left": "right", "right": "left", "Left": "Right", "Right": "Left"}
_FLIP_ACTION = {A_LEFT: A_RIGHT, A_RIGHT: A_LEFT, A_KEEP_LEFT: A_KEEP_RIGHT,
                A_KEEP_RIGHT: A_KEEP_LEFT}
_FLIP_HINT = {H_LEFT_LANE: H_RIGHT_LANE, H_RIGHT_LANE: H_LEFT_LANE}


def _sentences(low: list[str]) -> list[tuple[int, int]]:
    out, start = [], 0
    for i, w in enumerate(low):
        if w in (".", ";"):
            out.append((start, i))
            start = i + 1
    if start < len(low):
        out.append((start, len(low)))
    return out


def _side_free(f: SceneFacts, side: str, distance_m: float) -> bool:
    """No vehicle on that side (|y| > 0.5 m) within distance +- 8 m."""
    for v in f.vehicles:
        on_side = v.y_m > 0.5 if side == "left" else v.y_m < -0.5
        if on_side and abs(v.distance_m - distance_m) < 8.0 + 0.1 * distance_m:
            return False
    return True


def _wrong_side(tokens: list[str], f: SceneFacts, rng: random.Random) -> list[str] | None:
    low = [t.lower() for t in tokens]
    nav = f.nav
    taken = {(nav.current_action, nav.hint), (nav.next_action, nav.next_hint)}
    candidates: list[int] = []
    matches = _scan(low)
    in_match = {}
    for m in matches:
        for k in range(m.start, m.end):
            in_match[k] = m
    for s_lo, s_hi in _sentences(low):
        sent = low[s_lo:s_hi]
        for k in range(s_lo, s_hi):
            if low[k] not in ("left", "right"):
                continue
            m = in_match.get(k)
            if m is not None:
                if m.kind in ("action", "action_noun") and m.value in _FLIP_ACTION:
                    flipped = _FLIP_ACTION[m.value]
                    if all(a != flipped for a, _ in taken):
                        candidates.append(k)
                elif m.kind == "hint" and m.value in _FLIP_HINT:
                    if all(h != _FLIP_HINT[m.value] for _, h in taken):
                        candidates.append(k)
                continue
            if any(w in P.VEHICLE_NOUNS for w in sent):
                nums = [float(w) for w in sent if w.replace(".", "", 1).isdigit()]
                if nums and _side_free(f, _FLIP[low[k]], nums[0]):
                    candidates.append(k)
            elif sent and sent[0] in ("we", "our") and "lane" in sent and f.lane is not None \
                    and f.lane.count >= 2 and f.lane.position in ("left", "right"):
                candidates.append(k)
    if not candidates:
        return None
    k = rng.choice(candidates)
    out = list(tokens)
    out[k] = _FLIP[out[k]]
    return out


def _phantom(tokens: list[str], qtype: str, f: SceneFacts, rng: random.Random
             ) -> list[str] | None:
    if qtype not in ("scene", "decision", "plan"):
        return None
    d = rng.randint(6, 40)
    if f.lead is None and rng.random() < 0.5:
        sentence = f"The lead vehicle is {d} m ahead in our lane, stopped."
    elif f.light is None and rng.random() < 0.5:
        sentence = f"The traffic light ahead is {rng.choice(LIGHT_STATES)}, {d} m away."
    else:
        lon, side = rng.choice([("behind", "left"), ("behind", "right"), ("ahead", "left"),
                                ("ahead", "right"), ("beside", "left"), ("beside", "right")])
        x = {"ahead": 1.0, "behind": -1.0, "beside": 0.0}[lon]
        for v in f.vehicles:   # nothing within 10 m of the distance on that side and end
            same_side = v.y_m > 0.3 if side == "left" else v.y_m < -0.3
            same_end = (x == 0 and abs(v.x_m) < 10) or (x > 0 and v.x_m > -1) or (
                x < 0 and v.x_m < 1)
            if same_side and same_end and abs(v.distance_m - d) < 10.0 + 0.1 * d:
                return None
        where = rng.choice(P.DIRECTION_PHRASES[(lon, side)])
        sentence = f"A car is {d} m {where}."
    new = pre_tokenize(sentence)
    if qtype == "plan":
        ranges, _ = split_parts(tokens, "plan")
        if "local" not in ranges:
            return None
        at = ranges["local"][0]
        return tokens[:at] + new + tokens[at:]
    return new + tokens if qtype == "decision" else tokens + new


def _wrong_light(tokens: list[str], f: SceneFacts, rng: random.Random) -> list[str] | None:
    if f.light is None:
        return None
    idx = [k for k, t in enumerate(tokens) if t.lower() in ("red", "yellow", "green")]
    if not idx:
        return None
    k = rng.choice(idx)
    others = [c for c in ("red", "yellow", "green") if c != f.light.state]
    out = list(tokens)
    out[k] = rng.choice(others)
    return out


def _decision(tokens: list[str], qtype: str, f: SceneFacts, rng: random.Random
              ) -> list[str] | None:
    if qtype not in ("decision", "plan"):
        return None
    low = [t.lower() for t in tokens]
    m = f.motion
    v0, v1, vmin = m.speed_mps, m.end_speed_mps, m.min_speed_mps
    longs = [x for x in _scan(low) if x.kind == "long"]
    turns = [x for x in _scan(low) if x.kind == "action" and x.value in (A_LEFT, A_RIGHT)]
    if longs:
        if vmin >= 3.0:
            new_long = rng.choice(("stop", "wait"))
        elif v0 < 0.3 and v1 < 0.2 and m.travelled_m < 0.3:
            new_long = rng.choice(("accelerate", "start"))
        elif v1 <= v0 - 2.0:
            new_long = "accelerate"
        elif v1 >= v0 + 2.0 and vmin >= 2.0:
            new_long = "stop"
        else:
            new_long = None
        if new_long is not None:
            span = rng.choice(longs)
            phrase = pre_tokenize(rng.choice(P.LONG_PHRASES[new_long]))
            if tokens[span.start][0].isupper():
                phrase[0] = phrase[0][0].upper() + phrase[0][1:]
            return tokens[:span.start] + phrase + tokens[span.end:]
    # an executed turn the other way (the local part's turn decisions)
    if turns and abs(m.heading_change_rad) > 0.7:
        local = split_parts(tokens, "plan")[0].get("local", (0, len(tokens)))
        inside = [t for t in turns if local[0] <= t.start < local[1]]
        if inside:
            t = rng.choice(inside)
            out = list(tokens)
            for k in range(t.start, t.end):
                if out[k] in _FLIP:
                    out[k] = _FLIP[out[k]]
            return out
    return None


def _wrong_exit(tokens: list[str], f: SceneFacts, rng: random.Random) -> list[str] | None:
    low = [t.lower() for t in tokens]
    idx = [k for k in range(len(low) - 1) if low[k] in P.ORDINALS and low[k + 1] == "exit"]
    if not idx:
        return None
    k = rng.choice(idx)
    true = {f.nav.exit_number, f.nav.next_exit_number}
    choices = [n for n in range(1, max(6, max(true) + 3)) if n not in true]
    out = list(tokens)
    out[k] = P.ORDINALS[rng.choice(choices) - 1]
    return out


def corrupt(category: str, answer: str, qtype: str, f: SceneFacts, rng: random.Random
            ) -> str | None:
    """The answer with one claim made false, or None when this answer/sample offers none."""
    if category not in CATEGORIES:
        raise ValueError(f"category: unknown {category!r}; known: {CATEGORIES}")
    tokens = pre_tokenize(answer)
    if category == "wrong_side":
        out = _wrong_side(tokens, f, rng)
    elif category == "phantom":
        out = _phantom(tokens, qtype, f, rng)
    elif category == "wrong_light":
        out = _wrong_light(tokens, f, rng)
    elif category == "decision_vs_trajectory":
        out = _decision(tokens, qtype, f, rng)
    else:
        out = _wrong_exit(tokens, f, rng)
    if out is None:
        return None
    text = detokenize(out)
    return None if text == answer else text
