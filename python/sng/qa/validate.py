"""Three-step validation of an answer against the sample's ground truth (the paper's accuracy
verification, consistency validation, language refinement), applied to every annotator's output.

1. **accuracy**: every maneuver, vehicle, traffic light, lane and waypoint the answer names
   (read back by ``parse.parse``) exists in the ground truth (``facts.SceneFacts``) with the
   attributes it gives, within stated tolerances;
2. **consistency**: the stated decision agrees with the expert's future (``facts.Motion``) and the
   SNG: "turn left" over a future that turns right, "stop" over one that keeps 8 m/s, "keep the
   lane" over a lane change, "stop for the green light" are rejected;
3. **language**: the text after refinement (``normalize``: Unicode punctuation to ASCII, unit
   words to "m", markdown and spacing, a capital first letter, a final ".") is canonical under the
   text rule, uses only the QA vocabulary and number formats, has the question type's format (the
   plan's three parts in order, 8 waypoints) and length, no doubled word or sentence.

``validate`` runs all three and reports each step's reasons; an answer is kept only when all
pass. Text that stays unreadable after refinement fails the language step only (the others are
not run on it).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from itertools import pairwise

from sng.models.tokenizer import canonical_text, pre_tokenize
from sng.qa import phrases as P
from sng.qa.facts import A_ROUNDABOUT, A_STRAIGHT, A_UTURN, H_EXIT, SceneFacts
from sng.qa.grounded import AHEAD_M, LEFTISH, RIGHTISH, SIDE_M
from sng.qa.parse import Claims, ManeuverClaim, VehicleClaim, parse

STEPS = ("accuracy", "consistency", "language")
#: [tokens] (min, max) per question type
LENGTH_LIMITS = {"navigation": (3, 64), "scene": (4, 160), "decision": (2, 96),
                 "trajectory": (41, 60), "plan": (50, 320)}
ALLOWED_PUNCT = set("(),.:;-/%")
WAYPOINTS = 8
#: waypoint tolerance of annotations [m]: the one-decimal rounding
ANNOTATION_WAYPOINT_TOL_M = 0.051
VEHICLE_SIDE_MARGIN_M = 0.8     # [m] a side claim holds for |y| beyond SIDE_M minus this
VEHICLE_LON_MARGIN_M = 2.0      # [m] an ahead / behind claim holds for |x| beyond AHEAD_M - this
EXECUTE_TURN_RAD = 0.2          # [rad] a future that executes a turn changes heading this much
UTURN_RAD = 1.2                 # [rad] ... a U-turn
OPPOSITE_TURN_RAD = 0.35        # [rad] a prepared turn is contradicted by a turn this large away
GO_STRAIGHT_MAX_RAD = 0.6       # [rad] "go straight" holds for a heading change below this


def maneuver_tol_m(true_m: float) -> float:
    """[m] said vs true distance to a maneuver: 3 m + 10 % + half the TBT rounding step."""
    half_step = 0.5 if true_m < 10 else 2.5 if true_m < 100 else 25.0 if true_m < 1000 else 250.0
    return 3.0 + 0.1 * true_m + half_step


def vehicle_tol_m(true_m: float) -> float:
    return 1.5 + 0.1 * true_m


def speed_tol_mps(true_mps: float) -> float:
    return 1.0 + 0.1 * true_mps


def light_tol_m(true_m: float) -> float:
    return 2.0 + 0.1 * true_m


@dataclass
class Verdict:
    ok: bool
    text: str                                      # the refined text that was checked
    reasons: dict[str, list[str]] = field(default_factory=dict)   # step -> reasons
    claims: Claims | None = None
    refined: bool = False                          # normalize changed the text

    @property
    def failed(self) -> list[str]:
        """The steps that failed, in the paper's order."""
        return [s for s in STEPS if self.reasons.get(s)]

    @property
    def first_failed(self) -> str | None:
        f = self.failed
        return f[0] if f else None


# ---------------------------------------------------------------- language refinement

_UNICODE = {"\u2018": "'", "\u2019": "'", "\u201c": '"', "\u201d": '"', "\u2013": "-",
            "\u2014": "-", "\u2212": "-", "\u00a0": " ", "\u2026": "...", "\u00d7": "x"}
_UNITS = [(re.compile(r"\b(metres|meters|metre|meter)\b", re.IGNORECASE), "m"),
          (re.compile(r"\b(seconds|second|secs|sec)\b(?!\s+(exit|lane))", re.IGNORECASE), "s"),
          (re.compile(r"\bmeters per second\b|\bm per s\b", re.IGNORECASE), "m/s")]
_MARKDOWN = re.compile(r"(\*\*|__|`|^#+\s*|^\s*[-*]\s+)", re.MULTILINE)


def normalize(text: str) -> str:
    """Language refinement: the answer as the language check wants it, when that is a matter of
    form (Unicode punctuation, unit words, markdown, spacing, a capital first letter, a final
    full stop). Words and facts are never changed. Text that stays non-ASCII is returned as
    refined so far (the language check rejects it)."""
    t = "".join(_UNICODE.get(c, c) for c in str(text))
    t = _MARKDOWN.sub("", t)
    for rx, rep in _UNITS[2:] + _UNITS[:2]:
        t = rx.sub(rep, t)
    t = " ".join(t.split())
    t = t.strip().strip('"').strip()
    try:
        t = canonical_text(t)
    except ValueError:
        return t
    if t and t[0].isalpha():
        t = t[0].upper() + t[1:]
    if t and t[-1] not in ".!?":
        t += "."
    return t


def check_language(text: str, qtype: str, claims: Claims | None) -> list[str]:
    out: list[str] = []
    if not text.strip():
        return ["empty answer"]
    try:
        tokens = pre_tokenize(text)
    except ValueError as e:
        return [str(e)]
    if canonical_text(text) != text:
        out.append("spacing is not canonical")
    lo, hi = LENGTH_LIMITS[qtype]
    if not lo <= len(tokens) <= hi:
        out.append(f"length {len(tokens)} tokens outside [{lo}, {hi}] for {qtype}")
    vocab = P.vocabulary()
    bad_words = sorted({t for t in tokens if t[0].isalpha() and t.lower() not in vocab})
    if bad_words:
        out.append(f"words not in the vocabulary: {bad_words[:8]}")
    bad_nums = sorted({t for t in tokens if t[0].isdigit() and not P.number_ok(t)})
    if bad_nums:
        out.append(f"numbers not in the formats: {bad_nums[:8]}")
    bad_punct = sorted({t for t in tokens if not t[0].isalnum() and t not in ALLOWED_PUNCT})
    if bad_punct:
        out.append(f"punctuation not allowed: {bad_punct}")
    low = [t.lower() for t in tokens]
    doubled = [w for a, w in pairwise(low) if a == w and w[0].isalpha()]
    if doubled:
        out.append(f"doubled word: {doubled[0]!r}")
    sentences = [s.strip().lower() for s in re.split(r"(?<=[.!?])\s+", text) if s.strip()]
    if len(sentences) != len(set(sentences)):
        out.append("a sentence is repeated")
    for s in re.split(r"(?<=[.!?])\s+", text):
        if s and s[0].isalpha() and not s[0].isupper():
            out.append(f"sentence does not start with a capital letter: {s[:30]!r}")
            break
    if text[-1] != ".":
        out.append("does not end with a full stop")
    if claims is not None:
        out += _format(qtype, claims)
    return out


def _format(qtype: str, c: Claims) -> list[str]:
    out = []
    if qtype == "plan":
        if c.missing_parts:
            out.append(f"missing parts: {c.missing_parts}")
        elif list(c.parts) != ["global", "local", "waypoints"]:
            out.append(f"parts out of order: {list(c.parts)}")
        for name in c.parts:
            if not c.parts[name].strip(" ."):
                out.append(f"part {name!r} is empty")
    if qtype in ("plan", "trajectory") and (c.waypoints is None or len(c.waypoints) != WAYPOINTS):
        out.append(f"{0 if c.waypoints is None else len(c.waypoints)} waypoints, expected "
                   f"{WAYPOINTS}")
    nav = [m for m in c.maneuvers if m.role == "nav"]
    if qtype in ("plan", "navigation") and not nav and not c.nothing:
        out.append("the navigation summary names no maneuver")
    if qtype in ("plan", "decision") and not any(d.kind == "long" for d in c.decisions):
        out.append("the local planning states no decision")
    if qtype == "scene" and not (c.vehicles or c.lights):
        out.append("the scene names no vehicle and no traffic light")
    return out


# ---------------------------------------------------------------- accuracy

def _maneuver_ok(m: ManeuverClaim, f: SceneFacts) -> str | None:
    nav = f.nav
    slots = [("current", nav.current_action, nav.hint, nav.exit_number),
             ("next", nav.next_action, nav.next_hint, nav.next_exit_number)]
    if m.role == "decision":
        allowed = slots            # a decision may be about the current or the next maneuver
    else:
        allowed = [s for s in slots if s[0] == m.slot]
    for slot, action, hint, exit_number in allowed:
        if m.action is not None and m.action != action:
            continue
        if m.hint is not None and (m.hint != hint or (
                hint == H_EXIT and m.exit_number != exit_number)):
            continue
        if m.distance_m is not None and slot == "current" and abs(
                m.distance_m - nav.distance_m) > maneuver_tol_m(nav.distance_m):
            continue
        if m.distance_m is not None and slot == "next" and m.distance_m < nav.distance_m - 3.0:
            continue
        if m.now and slot == "current" and nav.time_s >= 2.0:
            continue
        return None
    what = (f"action {m.action}" if m.action is not None else
            f"hint {m.hint}" + (f" exit {m.exit_number}" if m.hint == H_EXIT else ""))
    return (f"{m.role} maneuver ({what}, slot {m.slot}, distance {m.distance_m}) is not the SNG's "
            f"(current {nav.current_action}/{nav.hint}/{nav.exit_number} at "
            f"{nav.distance_m:.0f} m, next {nav.next_action}/{nav.next_hint}/"
            f"{nav.next_exit_number}): {m.text!r}")


def _vehicle_matches(c: VehicleClaim, v, along_route: bool = False) -> bool:
    """Does vehicle v have the claim's attributes? In our lane (and for the lead vehicle,
    ``along_route``) the distance is along the route and "ahead" is the route's; elsewhere the
    distance is straight and the directions are the ego frame's."""
    along = along_route or c.in_lane
    if c.in_lane and not v.in_path:
        return False
    true_d = v.route_ds_m if along else v.distance_m
    if c.distance_m is not None and not c.negated and abs(
            c.distance_m - true_d) > vehicle_tol_m(true_d):
        return False
    if along:
        pass
    elif c.lon == "ahead" and v.x_m < AHEAD_M - VEHICLE_LON_MARGIN_M:
        return False
    if c.lon == "behind" and v.x_m > -(AHEAD_M - VEHICLE_LON_MARGIN_M):
        return False
    if c.lon == "beside" and abs(v.x_m) > AHEAD_M + VEHICLE_LON_MARGIN_M + 2.0:
        return False
    if not along:
        bend = 0.1 * abs(v.x_m)      # an ego-frame side on a curved road
        if c.side == "left" and v.y_m < SIDE_M - VEHICLE_SIDE_MARGIN_M:
            return False
        if c.side == "right" and v.y_m > -(SIDE_M - VEHICLE_SIDE_MARGIN_M):
            return False
        if c.side == "centre" and abs(v.y_m) > SIDE_M + VEHICLE_SIDE_MARGIN_M + bend:
            return False
    if c.stopped is True and v.speed_mps >= 1.0:
        return False
    if c.stopped is False and v.speed_mps < 0.2:
        return False
    return c.speed_mps is None or abs(c.speed_mps - v.speed_mps) <= speed_tol_mps(v.speed_mps)


def _vehicle_ok(c: VehicleClaim, f: SceneFacts) -> str | None:
    if c.negated:
        horizon = c.within_m if c.within_m is not None else (c.distance_m or 60.0)
        if c.lead or c.in_lane:
            hits = [v for v in f.vehicles if v.in_path and v.route_ds_m <= horizon - 2.0]
        else:
            hits = [v for v in f.vehicles if v.distance_m <= horizon - 2.0 and _vehicle_matches(
                VehicleClaim(lon=c.lon, side=c.side), v)]
        return None if not hits else (f"says no vehicle, but vehicle {hits[0].id} is "
                                      f"{hits[0].distance_m:.0f} m away: {c.text!r}")
    if c.lead:
        if f.lead is None:
            return f"names a lead vehicle, there is none: {c.text!r}"
        ok = _vehicle_matches(VehicleClaim(distance_m=c.distance_m, stopped=c.stopped,
                                           speed_mps=c.speed_mps), f.lead, along_route=True)
        return None if ok else (f"lead vehicle attributes differ (true {f.lead.route_ds_m:.1f} m, "
                                f"{f.lead.speed_mps:.1f} m/s): {c.text!r}")
    if any(_vehicle_matches(c, v) for v in f.vehicles):
        return None
    return f"names a vehicle that is not there: {c.text!r}"


def accuracy(c: Claims, f: SceneFacts, waypoint_tol_m: float = ANNOTATION_WAYPOINT_TOL_M
             ) -> list[str]:
    out = []
    for m in c.maneuvers:
        r = _maneuver_ok(m, f)
        if r:
            out.append(r)
    for n in c.nothing:
        nav = f.nav
        if not nav.nothing_ahead and n.distance_m > nav.distance_m + maneuver_tol_m(
                nav.distance_m):
            out.append(f"says no maneuver for {n.distance_m:.0f} m, the SNG has one at "
                       f"{nav.distance_m:.0f} m")
        elif nav.nothing_ahead and abs(n.distance_m - nav.distance_m) > maneuver_tol_m(
                nav.distance_m) and n.distance_m > nav.distance_m:
            out.append(f"says {n.distance_m:.0f} m to go, the route ends in "
                       f"{nav.distance_m:.0f} m")
    for v in c.vehicles:
        r = _vehicle_ok(v, f)
        if r:
            out.append(r)
    for li in c.lights:
        if li.negated:
            if f.light is not None:
                out.append(f"says no traffic light, there is a {f.light.state} one "
                           f"{f.light.distance_m:.0f} m ahead: {li.text!r}")
            continue
        if f.light is None:
            out.append(f"names a traffic light, there is none ahead: {li.text!r}")
        elif li.state is not None and li.state != f.light.state:
            out.append(f"light is {f.light.state}, the answer says {li.state}: {li.text!r}")
        elif li.distance_m is not None and abs(li.distance_m - f.light.distance_m) > light_tol_m(
                f.light.distance_m):
            out.append(f"light is {f.light.distance_m:.0f} m ahead, the answer says "
                       f"{li.distance_m:.0f} m: {li.text!r}")
    for ln in c.lanes:
        lane = f.lane
        if lane is None:
            out.append(f"names the ego's lane, the ego is on no lane (junction): {ln.text!r}")
            continue
        if ln.count is not None and ln.count != lane.count:
            out.append(f"road has {lane.count} lanes, the answer says {ln.count}: {ln.text!r}")
        if ln.position is not None and ln.position != lane.position and not (
                ln.position == "middle" and lane.position == "middle"):
            out.append(f"ego is in the {lane.position} lane, the answer says {ln.position}: "
                       f"{ln.text!r}")
        if ln.index_from_right is not None and ln.index_from_right != lane.index_from_right:
            out.append(f"ego lane index {lane.index_from_right}, the answer says "
                       f"{ln.index_from_right}: {ln.text!r}")
    for e in c.ego:
        v0 = f.motion.speed_mps
        if e.stopped is True and v0 >= 1.0:
            out.append(f"says the ego is stopped, it drives {v0:.1f} m/s")
        if e.speed_mps is not None and abs(e.speed_mps - v0) > speed_tol_mps(v0):
            out.append(f"ego speed {v0:.1f} m/s, the answer says {e.speed_mps:.0f}")
    if c.waypoints:
        if len(c.waypoints) != WAYPOINTS:
            out.append(f"{len(c.waypoints)} waypoints, expected {WAYPOINTS}")
        else:
            err = max(max(abs(x - f.future[i, 0]), abs(y - f.future[i, 1]))
                      for i, (x, y) in enumerate(c.waypoints))
            if err > waypoint_tol_m:
                out.append(f"waypoints differ from the expert's by up to {err:.2f} m")
    if any(d.value == "give_way" for d in c.decisions) and not f.give_way and not (
            f.nav.current_action == A_ROUNDABOUT and f.nav.distance_m <= 40.0):
        out.append("says give way: nothing to give way to (no give-way tag, no roundabout entry)")
    return out


# ---------------------------------------------------------------- consistency

_LONG_GROUPS = {"stop": "brake", "wait": "brake", "slow": "brake", "give_way": "brake",
                "keep": "go", "accelerate": "go", "start": "go", "follow": "go"}


def _long_ok(value: str, f: SceneFacts) -> str | None:
    m = f.motion
    v0, v1, vmin = m.speed_mps, m.end_speed_mps, m.min_speed_mps
    ok = {
        "stop": vmin <= 1.5 or v1 <= 1.5,
        "wait": v0 <= 1.0 and m.travelled_m <= 3.0,
        "slow": v1 <= v0 - 0.3 or vmin <= v0 - 0.5 or vmin <= 1.0,
        "keep": abs(v1 - v0) <= 2.0 and vmin >= v0 - 2.5,
        "accelerate": v1 >= v0 + 0.3,
        "start": v0 <= 1.5 and v1 >= v0 + 0.3,
        "follow": v1 >= 0.3 or v0 >= 0.3 or m.travelled_m >= 1.0,
        "give_way": vmin <= max(v0 - 0.3, 1.0),
    }[value]
    if ok:
        return None
    return (f"says {value!r}, the expert goes from {v0:.1f} to {v1:.1f} m/s (slowest "
            f"{vmin:.1f} m/s, {m.travelled_m:.1f} m in 4 s)")


def consistency(c: Claims, f: SceneFacts) -> list[str]:
    out = []
    m, nav = f.motion, f.nav
    longs = [d for d in c.decisions if d.kind == "long"]
    for d in longs:
        r = _long_ok(d.value, f)
        if r:
            out.append(r)
        same = [s for n, s in c.local_lights if n == d.sentence]
        if _LONG_GROUPS[d.value] == "brake" and "green" in same and not (
                {"red", "yellow"} & set(same)):
            out.append(f"says {d.value!r} for a green light: {d.text!r}")
        if _LONG_GROUPS[d.value] == "go" and "red" in same:
            out.append(f"says {d.value!r} for a red light: {d.text!r}")
    groups = {_LONG_GROUPS[d.value] for d in longs}
    if len(groups) > 1 and not any(d.value in ("start", "give_way") for d in longs):
        out.append(f"states both braking and going: {[d.value for d in longs]}")
    for d in (d for d in c.decisions if d.kind == "lat"):
        if d.value == "keep_lane" and m.lane_change is not None:
            out.append(f"says keep the lane, the expert changes to the {m.lane_change} lane")
        if d.value.startswith("change_") and m.lane_change != d.value[7:]:
            out.append(f"says {d.value.replace('_', ' to the ')} lane, the expert "
                       f"{'changes to the ' + m.lane_change if m.lane_change else 'keeps its'}"
                       " lane")
        if d.value == "ring" and not (nav.on_ring or nav.current_action == A_ROUNDABOUT
                                      or "roundabout" in f.tags):
            out.append("says drive around the roundabout, there is none")
    dyaw = m.heading_change_rad
    for mc in (x for x in c.maneuvers if x.role == "decision"):
        a = mc.action
        if a is None:
            continue
        left, right = a in LEFTISH, a in RIGHTISH
        if mc.prepare:
            if (left and dyaw < -OPPOSITE_TURN_RAD) or (right and dyaw > OPPOSITE_TURN_RAD):
                out.append(f"prepares to go {'left' if left else 'right'}, the expert turns "
                           f"{'right' if left else 'left'} ({dyaw:+.2f} rad): {mc.text!r}")
            continue
        if a == A_UTURN and dyaw < UTURN_RAD:
            out.append(f"says U-turn, the expert's heading changes {dyaw:+.2f} rad")
        elif left and a != A_UTURN and dyaw < EXECUTE_TURN_RAD and m.lane_change != "left":
            out.append(f"says go left now, the expert's heading changes {dyaw:+.2f} rad: "
                       f"{mc.text!r}")
        elif right and dyaw > -EXECUTE_TURN_RAD and m.lane_change != "right":
            out.append(f"says go right now, the expert's heading changes {dyaw:+.2f} rad: "
                       f"{mc.text!r}")
        elif a == A_STRAIGHT and abs(dyaw) > GO_STRAIGHT_MAX_RAD:
            out.append(f"says go straight, the expert's heading changes {dyaw:+.2f} rad")
    return out


def validate(answer: str, qtype: str, f: SceneFacts,
             waypoint_tol_m: float = ANNOTATION_WAYPOINT_TOL_M) -> Verdict:
    """The three steps on one answer; ``Verdict.text`` is the refined text (the one to keep)."""
    if qtype not in P.QUESTION_TYPES:
        raise ValueError(f"qtype: unknown {qtype!r}; known: {P.QUESTION_TYPES}")
    text = normalize(answer)
    v = Verdict(ok=False, text=text, refined=text != answer)
    try:
        claims = parse(text, qtype)
    except ValueError as e:
        v.reasons["language"] = [str(e)]
        return v
    v.claims = claims
    v.reasons["language"] = check_language(text, qtype, claims)
    v.reasons["accuracy"] = accuracy(claims, f, waypoint_tol_m)
    v.reasons["consistency"] = consistency(claims, f)
    v.ok = not any(v.reasons.values())
    return v

