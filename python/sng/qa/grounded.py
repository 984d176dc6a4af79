"""The grounded annotator: answers composed from a sample's privileged facts (``facts.py``) in
the phrases of ``phrases.py``, with varied wording, deterministic by seed.

Answers follow the paper's three parts (docs/definitions.md section 6): global planning (the
navigation summary), local planning (the decision and its cause), waypoints. Question types:
``plan`` (all three parts, the paper's question), ``navigation``, ``scene``, ``decision``,
``trajectory``.
"""

from __future__ import annotations

import random

from sng.qa import phrases as P
from sng.qa.facts import (
    A_KEEP_LEFT,
    A_KEEP_RIGHT,
    A_LEFT,
    A_NONE,
    A_RIGHT,
    A_ROUNDABOUT,
    A_STRAIGHT,
    A_UTURN,
    H_LEFT_LANE,
    H_NONE,
    H_RIGHT_LANE,
    SceneFacts,
    Vehicle,
)

OTHERS_RADIUS_M = 30.0     # [m] other vehicles mentioned in the scene
MAX_OTHERS = 3             # [-] at most this many besides the lead
SIDE_M = 1.6               # [m] |y| beyond which a vehicle is on the left / right
AHEAD_M = 3.0              # [m] x beyond which a vehicle is ahead (behind: below -AHEAD_M)
PREPARE_RANGE_M = 100.0    # [m] a maneuver this close is prepared for
CAUSE_LEAD_M = 35.0        # [m] a lead vehicle this close explains slowing down
FOLLOW_M = 40.0            # [m] a lead vehicle this close is followed
LEFTISH = (A_LEFT, A_KEEP_LEFT, A_UTURN)
RIGHTISH = (A_RIGHT, A_KEEP_RIGHT)


def say_distance(d_m: float) -> int:
    """A distance to a maneuver as said: nearest metre below 20 m, nearest 5 m below 100 m, the
    TBT grammar's rounding above (RoundTbtNumber: 50 m steps, 500 m above 1 km)."""
    if d_m < 20.0:
        return round(d_m)
    if d_m < 100.0:
        return int(5 * round(d_m / 5.0))
    from sng import core
    return int(core.RoundTbtNumber(d_m))


def fmt_coord(v: float) -> str:
    s = f"{v:.1f}"
    return "0.0" if s == "-0.0" else s


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def maneuver_phrase(action: int, hint: int, exit_number: int, rng: random.Random) -> str:
    """One maneuver with its hint, in the order the TBT grammar says them."""
    def hint_p() -> str:
        return P.fill_ord(rng.choice(P.HINT_PHRASES[hint]), exit_number)

    if action == A_NONE:
        return hint_p()
    act = rng.choice(P.ACTION_PHRASES[action])
    if hint == H_NONE:
        return act
    if hint in (H_LEFT_LANE, H_RIGHT_LANE):
        return f"{hint_p()} and {act}"
    return f"{act} and {hint_p()}"


def navigation(f: SceneFacts, rng: random.Random) -> str:
    nav = f.nav
    if nav.nothing_ahead:
        return _cap(rng.choice(P.NOTHING_PHRASES).format(d=say_distance(nav.distance_m))) + "."
    when = (rng.choice(P.NOW_PHRASES) if nav.time_s < 1.0 else
            rng.choice(P.WHEN_PHRASES).format(d=say_distance(nav.distance_m)))
    first = f"{when}, {maneuver_phrase(nav.current_action, nav.hint, nav.exit_number, rng)}."
    opener = rng.choice(P.ROUTE_OPENERS)
    text = f"{_cap(opener)} {first}" if opener else _cap(first)
    if nav.next_action != A_NONE or nav.next_hint != H_NONE:
        then = rng.choice(P.THEN_MARKERS)
        nxt = maneuver_phrase(nav.next_action, nav.next_hint, nav.next_exit_number, rng)
        text += f" {_cap(then)}, {nxt}."
    return text


def direction_of(v: Vehicle) -> tuple[str, str] | None:
    lon = "ahead" if v.x_m > AHEAD_M else "behind" if v.x_m < -AHEAD_M else "beside"
    side = "left" if v.y_m > SIDE_M else "right" if v.y_m < -SIDE_M else "centre"
    return None if (lon, side) == ("beside", "centre") else (lon, side)


def _state(v: Vehicle) -> str:
    return "stopped" if v.stopped else f"moving at {round(v.speed_mps)} m/s"


def scene(f: SceneFacts, rng: random.Random) -> str:
    T = P.SCENE_TEMPLATES
    out: list[str] = []
    if f.lead is not None:
        out.append(rng.choice(T["lead"]).format(d=round(f.lead.route_ds_m), state=_state(f.lead),
                                                noun=rng.choice(("car", "vehicle"))))
    else:
        out.append(rng.choice(T["no_lead"]).format(d=rng.choice((40, 50, 60))))
    if f.light is not None:
        out.append(rng.choice(T["light"]).format(c=f.light.state, d=round(f.light.distance_m)))
    else:
        out.append(rng.choice(T["no_light"]))
    others = [v for v in f.vehicles if v is not f.lead and v.distance_m <= OTHERS_RADIUS_M]
    for v in others[:MAX_OTHERS]:
        where = direction_of(v)
        if where is None:
            continue
        sentence = rng.choice(T["other"]).format(
            noun=rng.choice(("car", "vehicle")), d=round(v.distance_m),
            dir=rng.choice(P.DIRECTION_PHRASES[where]),
            state_opt=", stopped" if v.stopped else "")
        if sentence not in out:          # two vehicles at the same said place: say it once
            out.append(sentence)
    if f.lane is not None and rng.random() < 0.7:
        pos = f.lane.position
        if pos == "only":
            out.append(rng.choice(T["only_lane"]))
        elif pos == "middle" and f.lane.count > 3:
            out.append(rng.choice(T["lane_ord"]).format(
                ord=P.ORDINALS[f.lane.index_from_right], n=f.lane.count))
        else:
            out.append(rng.choice(T["lane"]).format(pos=pos, n=f.lane.count))
    if rng.random() < 0.5:
        if f.motion.speed_mps < 0.5:
            out.append(rng.choice(T["ego_stopped"]))
        else:
            out.append(rng.choice(T["ego_moving"]).format(v=round(f.motion.speed_mps)))
    return " ".join(out)


def decide(f: SceneFacts) -> dict:
    """The decision labels: longitudinal (stop | wait | slow | keep | follow | accelerate |
    start), its cause (light | lead_stopped | lead_moving | give_way | bend | clear | green |
    lead_moves | none), lateral (keep_lane | change_left | change_right | execute | prepare) with
    the maneuver it is about."""
    m, lead, light, nav = f.motion, f.lead, f.light, f.nav
    long, cause = m.longitudinal, "none"
    if long in ("wait", "stop", "slow"):
        if (light is not None and light.state in ("red", "yellow")
                and light.distance_m <= m.travelled_m + 25.0):
            cause = "light"
        elif lead is not None and lead.route_ds_m <= CAUSE_LEAD_M:
            cause = "lead_stopped" if lead.stopped else "lead_moving"
        elif f.give_way:
            cause = "give_way"
        elif long == "slow" and (f.route_bend_rad > 0.5 or m.turn is not None):
            cause = "bend"
    elif long == "start":
        if light is not None and light.state == "green" and light.distance_m < 30.0:
            cause = "green"
        elif lead is not None and lead.route_ds_m <= FOLLOW_M and not lead.stopped:
            cause = "lead_moves"
        elif lead is None:
            cause = "clear"
    elif long == "keep":
        if lead is not None and lead.route_ds_m <= FOLLOW_M:
            long = "follow"
        elif lead is None:
            cause = "clear"
    elif long == "accelerate":
        if lead is None:
            cause = "clear"
        elif not lead.stopped and lead.route_ds_m <= FOLLOW_M:
            cause = "lead_moves"

    lat, action, hint, exit_number = "keep_lane", A_NONE, H_NONE, 0
    reach = m.travelled_m + 15.0
    if m.lane_change is not None:
        lat = "change_" + m.lane_change
    elif nav.current_action == A_ROUNDABOUT and nav.distance_m <= PREPARE_RANGE_M:
        lat = "execute" if nav.distance_m <= m.travelled_m + 5.0 else "prepare"
        action, hint, exit_number = A_ROUNDABOUT, nav.hint, nav.exit_number
    elif (m.turn == "left" and nav.current_action in LEFTISH and nav.distance_m <= reach) or (
            m.turn == "right" and nav.current_action in RIGHTISH and nav.distance_m <= reach):
        lat, action = "execute", nav.current_action
    elif nav.distance_m <= PREPARE_RANGE_M and (
            nav.current_action not in (A_NONE, A_STRAIGHT) or nav.hint != H_NONE):
        if m.turn is None or (m.turn == "left") == (nav.current_action in LEFTISH):
            lat, action, hint, exit_number = ("prepare", nav.current_action, nav.hint,
                                              nav.exit_number)
    return {"long": long, "cause": cause, "lat": lat, "action": action, "hint": hint,
            "exit_number": exit_number}


def decision(f: SceneFacts, rng: random.Random, labels: dict | None = None) -> str:
    d = labels or decide(f)
    lead, light = f.lead, f.light
    long_p = rng.choice(P.LONG_PHRASES[d["long"]])
    if d["long"] == "follow" and lead is not None:
        long_p += f" {round(lead.route_ds_m)} m ahead"
    c = d["cause"]
    if c == "none":
        first = long_p
    else:
        tpl = rng.choice(P.CAUSE_TEMPLATES[c])
        vals = {"c": light.state if light else "", "d": 0, "v": 0}
        if c == "light":
            vals["d"] = round(light.distance_m)
        elif c in ("lead_stopped", "lead_moving", "lead_moves"):
            vals["d"], vals["v"] = round(lead.route_ds_m), round(lead.speed_mps)
        elif c == "clear":
            vals["d"] = rng.choice((40, 50, 60))
        first = f"{long_p} {tpl.format(**vals)}"
    out = _cap(first) + "."
    lat = d["lat"]
    lat_cause = rng.choice(P.LAT_CAUSE_TEMPLATES)
    if lat in ("keep_lane", "change_left", "change_right"):
        second = ("follow the road" if lat == "keep_lane" and f.motion.turn is not None
                  else rng.choice(P.LAT_PHRASES[lat]))
        if lat != "keep_lane" and lat_cause:
            second += " " + lat_cause
    else:
        man = maneuver_phrase(d["action"], d["hint"], d["exit_number"], rng)
        if lat == "prepare":
            dist = say_distance(f.nav.distance_m)
            if d["action"] == A_NONE or d["action"] not in P.ACTION_NOUNS or rng.random() < 0.6:
                second = f"prepare to {man} in about {dist} m"
            else:
                second = (f"{rng.choice(('prepare for', 'get ready for'))} "
                          f"{P.ACTION_NOUNS[d['action']][0]} in about {dist} m")
        else:
            second = man
        if lat_cause:
            second += " " + lat_cause
    return out + " " + _cap(second) + "."


def waypoints(f: SceneFacts) -> str:
    return ", ".join(f"({fmt_coord(x)}, {fmt_coord(y)})" for x, y in f.future[:, :2]) + "."


def question(qtype: str, f: SceneFacts, rng: random.Random) -> str:
    return rng.choice(P.QUESTIONS[qtype]).format(tbt=f.nav.text)


def answer(qtype: str, f: SceneFacts, rng: random.Random) -> str:
    if qtype == "navigation":
        return navigation(f, rng)
    if qtype == "scene":
        return scene(f, rng)
    if qtype == "decision":
        return decision(f, rng)
    if qtype == "trajectory":
        return waypoints(f)
    if qtype == "plan":
        return (f"Global planning: {navigation(f, rng)} Local planning: {decision(f, rng)} "
                f"Waypoints: {waypoints(f)}")
    raise ValueError(f"question type: unknown {qtype!r}; known: {P.QUESTION_TYPES}")


class GroundedAnnotator:
    """``annotate(key, facts) -> [(qtype, question, answer)]``; the wording is drawn from
    ``random.Random(f"{seed}:{key}:{qtype}")`` (the same seed and key give the same text)."""

    name = "grounded"

    def __init__(self, seed: int = 0, question_types: tuple[str, ...] = P.QUESTION_TYPES) -> None:
        unknown = set(question_types) - set(P.QUESTION_TYPES)
        if unknown:
            raise ValueError(f"question_types: unknown {sorted(unknown)}; known: "
                             f"{P.QUESTION_TYPES}")
        self.seed, self.question_types = int(seed), tuple(question_types)

    def settings(self) -> dict:
        return {"name": self.name, "seed": self.seed, "question_types": list(self.question_types)}

    def annotate(self, key: str, f: SceneFacts) -> list[tuple[str, str, str]]:
        out = []
        for qtype in self.question_types:
            rng = random.Random(f"{self.seed}:{key}:{qtype}")
            out.append((qtype, question(qtype, f, rng), answer(qtype, f, rng)))
        return out

    def annotate_batch(self, items: list[tuple]) -> list[list[tuple]]:
        """``[(key, facts, sample)]`` -> per item [(qtype, question, answer, None)] (the
        annotator interface of ``generate``; None: no error)."""
        return [[(*row, None) for row in self.annotate(key, f)] for key, f, _ in items]
