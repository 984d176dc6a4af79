"""Answers read back into facts (claims), by the phrases of ``phrases.py``: what the validator and
the evaluation check against the ground truth (never string equality).

The text is cut by the project's text rule (``sng.models.tokenizer.pre_tokenize``) and matched
case-insensitively. Parts: a ``plan`` answer has "Global planning: ... Local planning: ...
Waypoints: ..."; other question types are one part (navigation -> global, decision -> local,
scene -> scene, trajectory -> waypoints). In the global part maneuver phrases are navigation
claims (a sentence that starts with "then" / "after that" / "afterwards" / "next" names the next
maneuver); in the local part they are decisions (after "prepare to / for": prepared), unless their
clause names the "navigation" or the "route". Vehicle, light, lane and ego mentions are read in
every part but the waypoints.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import pairwise

from sng.models.tokenizer import pre_tokenize
from sng.qa import phrases as P

PART_OF_TYPE = {"navigation": "global", "decision": "local", "scene": "scene",
                "trajectory": "waypoints"}
SENTENCE_ENDS = (".", ";", "!", "?")
_NUM = re.compile(r"^[0-9]+(\.[0-9]+)?$")


@dataclass
class ManeuverClaim:
    role: str                    # nav | decision
    slot: str                    # current | next (nav); current for decisions
    action: int | None = None    # maneuver_t.ACTION_*
    hint: int | None = None      # maneuver_t.HINT_*
    exit_number: int = 0
    distance_m: float | None = None
    now: bool = False
    prepare: bool = False
    text: str = ""


@dataclass
class NothingClaim:
    distance_m: float


@dataclass
class VehicleClaim:
    lead: bool = False
    negated: bool = False
    in_lane: bool = False
    distance_m: float | None = None
    within_m: float | None = None
    lon: str | None = None       # ahead | behind | beside
    side: str | None = None      # left | right | centre (None: not said)
    stopped: bool | None = None
    speed_mps: float | None = None
    text: str = ""


@dataclass
class LightClaim:
    negated: bool = False
    state: str | None = None
    distance_m: float | None = None
    text: str = ""


@dataclass
class LaneClaim:
    position: str | None = None  # left | right | middle | only
    index_from_right: int | None = None
    count: int | None = None
    text: str = ""


@dataclass
class EgoClaim:
    stopped: bool | None = None
    speed_mps: float | None = None
    text: str = ""


@dataclass
class DecisionClaim:
    kind: str                    # long | lat
    value: str                   # LONG_PHRASES / LAT_PHRASES key
    sentence: int = 0            # index of its sentence in the local part
    text: str = ""


@dataclass
class Claims:
    parts: dict[str, str] = field(default_factory=dict)
    maneuvers: list[ManeuverClaim] = field(default_factory=list)
    nothing: list[NothingClaim] = field(default_factory=list)
    vehicles: list[VehicleClaim] = field(default_factory=list)
    lights: list[LightClaim] = field(default_factory=list)
    lanes: list[LaneClaim] = field(default_factory=list)
    ego: list[EgoClaim] = field(default_factory=list)
    decisions: list[DecisionClaim] = field(default_factory=list)
    #: (sentence index, light state) of light claims in local sentences, for cause coherence
    local_lights: list[tuple[int, str]] = field(default_factory=list)
    waypoints: list[tuple[float, float]] | None = None
    missing_parts: list[str] = field(default_factory=list)

    def count(self) -> int:
        return (len(self.maneuvers) + len(self.nothing) + len(self.vehicles) + len(self.lights)
                + len(self.lanes) + len(self.ego) + len(self.decisions)
                + (len(self.waypoints) if self.waypoints else 0))


# ---------------------------------------------------------------- phrase matcher

@dataclass(frozen=True)
class _Pattern:
    words: tuple[str, ...]       # lower case; "{d}" a number, "{ord}" an ordinal
    kind: str
    value: object


def _pattern_words(text: str) -> tuple[str, ...]:
    text = text.replace("{d}", " PLACEHOLDERD ").replace("{ord}", " PLACEHOLDERORD ")
    out = []
    for w in pre_tokenize(text):
        out.append({"PLACEHOLDERD": "{d}", "PLACEHOLDERORD": "{ord}"}.get(w, w.lower()))
    return tuple(out)


@lru_cache(maxsize=1)
def _patterns() -> dict[str, list[_Pattern]]:
    pats: list[_Pattern] = []
    for a, ps in P.ACTION_PHRASES.items():
        pats += [_Pattern(_pattern_words(p), "action", a) for p in ps]
    for a, ps in P.ACTION_NOUNS.items():
        pats += [_Pattern(_pattern_words(p), "action_noun", a) for p in ps]
    for h, ps in P.HINT_PHRASES.items():
        pats += [_Pattern(_pattern_words(p), "hint", h) for p in ps]
    for h, ps in P.HINT_NOUNS.items():
        pats += [_Pattern(_pattern_words(p), "hint_noun", h) for p in ps]
    for k, ps in P.LONG_PHRASES.items():
        pats += [_Pattern(_pattern_words(p), "long", k) for p in ps]
    for k, ps in P.LAT_PHRASES.items():
        pats += [_Pattern(_pattern_words(p), "lat", k) for p in ps]
    pats += [_Pattern(_pattern_words(p), "when", None) for p in P.WHEN_PHRASES]
    pats += [_Pattern(_pattern_words(p), "now", None) for p in P.NOW_PHRASES]
    pats += [_Pattern(_pattern_words(p), "nothing", None) for p in P.NOTHING_PHRASES]
    pats += [_Pattern(_pattern_words("continue for {d} m"), "nothing", None)]   # TBT's own
    pats += [_Pattern(_pattern_words(p), "prepare", None) for p in P.PREPARE_MARKERS]
    by_first: dict[str, list[_Pattern]] = {}
    for p in pats:
        by_first.setdefault(p.words[0], []).append(p)
    for v in by_first.values():
        v.sort(key=lambda p: -len(p.words))
    return by_first


@dataclass
class _Match:
    start: int
    end: int
    kind: str
    value: object
    number: float | None = None
    ordinal: int = 0


def _is_number(w: str) -> bool:
    return bool(_NUM.match(w))


def _match_at(low: list[str], i: int, first: str) -> _Match | None:
    for p in _patterns().get(first, ()):
        if i + len(p.words) > len(low):
            continue
        num, ordn, ok = None, 0, True
        for k, w in enumerate(p.words):
            t = low[i + k]
            if w == "{d}":
                if not _is_number(t):
                    ok = False
                    break
                num = float(t)
            elif w == "{ord}":
                if t not in P.ORDINALS:
                    ok = False
                    break
                ordn = P.ORDINALS.index(t) + 1
            elif w != t:
                ok = False
                break
        if ok:
            return _Match(i, i + len(p.words), p.kind, p.value, num, ordn)
    return None


def _scan(low: list[str]) -> list[_Match]:
    out, i = [], 0
    while i < len(low):
        m = _match_at(low, i, low[i])
        if m is not None:
            out.append(m)
            i = m.end
        else:
            i += 1
    return out


# ---------------------------------------------------------------- parts and sentences

def split_parts(tokens: list[str], qtype: str) -> tuple[dict[str, tuple[int, int]], list[str]]:
    """Token ranges of the parts; for ``plan`` the three headers, else the one part."""
    low = [t.lower() for t in tokens]
    if qtype != "plan":
        return {PART_OF_TYPE.get(qtype, "scene"): (0, len(tokens))}, []
    heads = {"global": ("global", "planning", ":"), "local": ("local", "planning", ":"),
             "waypoints": ("waypoints", ":")}
    at: dict[str, int] = {}
    for name, h in heads.items():
        for i in range(len(low) - len(h) + 1):
            if tuple(low[i:i + len(h)]) == h:
                at[name] = i
                break
    missing = [n for n in heads if n not in at]
    order = sorted(at.items(), key=lambda kv: kv[1])
    ranges = {}
    for k, (name, i) in enumerate(order):
        end = order[k + 1][1] if k + 1 < len(order) else len(tokens)
        ranges[name] = (i + len(heads[name]), end)
    return ranges, missing


def _sentences(lo: int, hi: int, low: list[str]) -> list[tuple[int, int]]:
    out, start = [], lo
    for i in range(lo, hi):
        if low[i] in SENTENCE_ENDS:
            if i > start:
                out.append((start, i))
            start = i + 1
    if hi > start:
        out.append((start, hi))
    return out


def _distance_after(low: list[str], i: int, hi: int) -> tuple[float | None, int]:
    """The first "N m" (not "N m/s") in low[i:hi]: (N, index of N)."""
    for k in range(i, hi - 1):
        if _is_number(low[k]) and low[k + 1] == "m" and not (k + 2 < hi and low[k + 2] == "/"):
            return float(low[k]), k
    return None, -1


def _speed_in(low: list[str], i: int, hi: int) -> float | None:
    for k in range(i, hi - 3):
        if _is_number(low[k]) and low[k + 1:k + 4] == ["m", "/", "s"]:
            return float(low[k])
    return None


def _within(low: list[str], i: int, hi: int) -> float | None:
    for k in range(i, hi - 2):
        if low[k] == "within" and _is_number(low[k + 1]) and low[k + 2] == "m":
            return float(low[k + 1])
        if low[k:k + 2] == ["the", "next"] and k + 3 < hi and _is_number(low[k + 2]) \
                and low[k + 3] == "m":
            return float(low[k + 2])
    return None


# ---------------------------------------------------------------- mentions

def _vehicle_mentions(low: list[str], lo: int, hi: int, stops: set[int], claims: Claims,
                      text: str) -> None:
    nouns = [k for k in range(lo, hi) if low[k] in P.VEHICLE_NOUNS
             and not (k > lo and low[k - 1] in ("ego", "our"))]
    for n, k in enumerate(nouns):
        end = nouns[n + 1] if n + 1 < len(nouns) else hi
        for j in range(k + 1, end):
            if j in stops or low[j] == "and" or (low[j] == "," and not (
                    j + 1 < end and low[j + 1] in P.STOPPED_WORDS + P.MOVING_WORDS)):
                end = j
                break
        begin = max(lo, k - 3)
        before = low[begin:k]
        c = VehicleClaim(text=text)
        c.negated = "no" in before
        c.lead = k > lo and low[k - 1] in ("lead", "leading") or (
            k > lo + 1 and low[k - 2] in ("lead", "leading"))
        win = low[k + 1:end]
        c.distance_m, _ = _distance_after(low, k + 1, end)
        c.speed_mps = _speed_in(low, k + 1, end)
        c.within_m = _within(low, k + 1, end)
        if any(w in P.STOPPED_WORDS for w in win) or "stopped" in before:
            c.stopped = True
        elif any(w in P.MOVING_WORDS for w in win) or c.speed_mps is not None:
            c.stopped = False
        pairs = set(pairwise(win))
        c.in_lane = ("our", "lane") in pairs or ("same", "lane") in pairs
        if "ahead" in win or "front" in win:
            c.lon = "ahead"
        elif "behind" in win:
            c.lon = "behind"
        elif "beside" in win or "next" in win:
            c.lon = "beside"
        if "left" in win:
            c.side = "left"
        elif "right" in win:
            c.side = "right"
        elif c.lon in ("ahead", "behind") and not c.in_lane:
            c.side = "centre"
        if c.side in ("left", "right") and c.lon is None:
            c.lon = "beside"
        claims.vehicles.append(c)
    # "our lane is clear (for the next D m)": no vehicle ahead in our lane
    for k in range(lo, hi - 3):
        if low[k:k + 4] == ["our", "lane", "is", "clear"]:
            claims.vehicles.append(VehicleClaim(lead=True, negated=True, in_lane=True,
                                                lon="ahead", within_m=_within(low, k, hi),
                                                text=text))


def _light_mentions(low: list[str], lo: int, hi: int, claims: Claims, text: str,
                    sentence: int | None) -> None:
    for k in range(lo, hi):
        if low[k] != "light":
            continue
        if k + 1 < hi and low[k + 1] == "lane":     # not a light
            continue
        begin = max(lo, k - 4)
        before = low[begin:k]
        end = hi
        for j in range(k + 1, hi):
            if low[j] in ("and", "light") or low[j] in P.VEHICLE_NOUNS:
                end = j
                break
        win = low[k + 1:end]
        c = LightClaim(text=text, negated="no" in before)
        for w in before[-2:] + win:
            if w in P.LIGHT_COLOURS:
                c.state = P.LIGHT_COLOURS[w]
                break
        c.distance_m, _ = _distance_after(low, k + 1, end)
        claims.lights.append(c)
        if sentence is not None and c.state is not None:
            claims.local_lights.append((sentence, c.state))


def _lane_and_ego(low: list[str], lo: int, hi: int, claims: Claims, text: str) -> None:
    if hi <= lo or low[lo] not in ("we", "our"):
        return
    sent = low[lo:hi]
    if "lane" in sent and "change" not in sent and "move" not in sent:
        c = LaneClaim(text=text)
        for k in range(lo, hi):
            if low[k] != "lane":
                continue
            prev = low[k - 1] if k > lo else ""
            if prev in ("left", "right", "middle", "only"):
                c.position = prev
            elif prev in P.ORDINALS and low[k + 1:k + 4] == ["from", "the", "right"]:
                c.index_from_right = P.ORDINALS.index(prev)
            elif prev in P.COUNT_WORDS or _is_number(prev):   # "has one lane"
                c.count = P.COUNT_WORDS.get(prev) or int(float(prev))
                if c.count == 1:
                    c.position = "only"
        for k in range(lo, hi - 1):
            if low[k] == "of" and _is_number(low[k + 1]):
                c.count = int(float(low[k + 1]))
        if c.position or c.index_from_right is not None or c.count:
            claims.lanes.append(c)
        return
    if sent[0] == "our" and "speed" not in sent:
        return
    if any(w in P.STOPPED_WORDS for w in sent) and len(sent) <= 4:
        claims.ego.append(EgoClaim(stopped=True, text=text))
        return
    v = _speed_in(low, lo, hi)
    if v is not None and "vehicle" not in sent and "car" not in sent:
        claims.ego.append(EgoClaim(stopped=False, speed_mps=v, text=text))


# ---------------------------------------------------------------- the parts

def _global_part(tokens: list[str], low: list[str], lo: int, hi: int, claims: Claims) -> None:
    for s_lo, s_hi in _sentences(lo, hi, low):
        text = " ".join(tokens[s_lo:s_hi])
        j = s_lo
        slot = "current"
        for marker in P.THEN_MARKERS:
            mw = marker.split()
            if low[j:j + len(mw)] == mw:
                slot = "next"
                break
        matches = _scan(low[s_lo:s_hi])
        dist, now = None, False
        for m in matches:
            if m.kind == "when":
                dist = m.number
            elif m.kind == "now":
                now = True
            elif m.kind == "nothing":
                claims.nothing.append(NothingClaim(distance_m=m.number))
        for m in matches:
            if m.kind in ("action", "hint"):
                c = ManeuverClaim(role="nav", slot=slot, distance_m=dist, now=now, text=text)
                if m.kind == "action":
                    c.action = int(m.value)
                else:
                    c.hint, c.exit_number = int(m.value), m.ordinal
                claims.maneuvers.append(c)
        _vehicle_mentions(low, s_lo, s_hi, set(), claims, text)
        _light_mentions(low, s_lo, s_hi, claims, text, None)


def _local_part(tokens: list[str], low: list[str], lo: int, hi: int, claims: Claims) -> None:
    for n, (s_lo, s_hi) in enumerate(_sentences(lo, hi, low)):
        text = " ".join(tokens[s_lo:s_hi])
        matches = _scan(low[s_lo:s_hi])
        stops = {s_lo + m.start for m in matches if m.kind != "when"}
        cause_at = next((k for k in range(s_lo, s_hi) if low[k] in P.CAUSE_MARKERS), s_hi)
        prepare = False
        for idx, m in enumerate(matches):
            at = s_lo + m.start
            if m.kind == "prepare":
                prepare = True
                continue
            if m.kind in ("long", "lat"):
                claims.decisions.append(DecisionClaim(m.kind, str(m.value), n, text))
                continue
            if m.kind in ("action", "hint") or (prepare and m.kind.endswith("_noun")):
                nav = at > cause_at and any(w in P.NAV_MARKERS for w in low[cause_at:at])
                c = ManeuverClaim(role="nav" if nav else "decision", slot="current",
                                  prepare=prepare and not nav, text=text)
                if m.kind.startswith("action"):
                    c.action = int(m.value)
                else:
                    c.hint, c.exit_number = int(m.value), m.ordinal
                # "in about D m" after it (before the next maneuver) is its distance
                nxt = matches[idx + 1:]
                for m2 in nxt:
                    if m2.kind == "when":
                        c.distance_m = m2.number
                        break
                    if m2.kind in ("action", "hint", "long", "lat"):
                        break
                claims.maneuvers.append(c)
        _vehicle_mentions(low, s_lo, s_hi, stops, claims, text)
        _light_mentions(low, s_lo, s_hi, claims, text, n)
        _lane_and_ego(low, s_lo, s_hi, claims, text)


def _scene_part(tokens: list[str], low: list[str], lo: int, hi: int, claims: Claims) -> None:
    for s_lo, s_hi in _sentences(lo, hi, low):
        text = " ".join(tokens[s_lo:s_hi])
        _vehicle_mentions(low, s_lo, s_hi, set(), claims, text)
        _light_mentions(low, s_lo, s_hi, claims, text, None)
        _lane_and_ego(low, s_lo, s_hi, claims, text)


def _waypoints(tokens: list[str], lo: int, hi: int) -> list[tuple[float, float]]:
    pts, k = [], lo
    while k < hi:
        if tokens[k] == "(":
            j, vals = k + 1, []
            for _ in range(2):
                sign = 1.0
                if j < hi and tokens[j] == "-":
                    sign, j = -1.0, j + 1
                if j < hi and _is_number(tokens[j]):
                    vals.append(sign * float(tokens[j]))
                    j += 1
                if len(vals) == 1 and j < hi and tokens[j] == ",":
                    j += 1
            if len(vals) == 2 and j < hi and tokens[j] == ")":
                pts.append((vals[0], vals[1]))
                k = j + 1
                continue
        k += 1
    return pts


def parse(answer: str, qtype: str) -> Claims:
    """The claims of an answer of question type ``qtype`` (ValueError for text the text rule
    refuses: not ASCII, control characters)."""
    tokens = pre_tokenize(answer)
    low = [t.lower() for t in tokens]
    ranges, missing = split_parts(tokens, qtype)
    claims = Claims(missing_parts=missing)
    for name, (lo, hi) in ranges.items():
        claims.parts[name] = " ".join(tokens[lo:hi])
        if name == "global":
            _global_part(tokens, low, lo, hi, claims)
        elif name == "local":
            _local_part(tokens, low, lo, hi, claims)
        elif name == "scene":
            _scene_part(tokens, low, lo, hi, claims)
        elif name == "waypoints":
            claims.waypoints = _waypoints(tokens, lo, hi)
    return claims
