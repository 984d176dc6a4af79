"""The SNG-QA answer language: every phrase the grounded annotator writes and the parser reads,
its closed vocabulary, the number formats, and the word-level token table of QA text.

One table per concept, shared by writing (``grounded``) and reading (``parse``), so a phrase the
annotator can write is always one the parser understands (tested). Phrases are lower case; a
sentence's first letter is capitalised when written and lowered when read. Placeholders:
``{ord}`` an ordinal (first .. twelfth), ``{d}`` a distance [m] as an integer, ``{v}`` a speed
[m/s] as an integer, ``{n}`` a count.
"""

from __future__ import annotations

import re
from functools import lru_cache

from sng.qa.facts import (
    A_KEEP_LEFT,
    A_KEEP_RIGHT,
    A_LEFT,
    A_RIGHT,
    A_ROUNDABOUT,
    A_STRAIGHT,
    A_UTURN,
    H_ENTER_HW,
    H_EXIT,
    H_EXIT_HW,
    H_LEFT_LANE,
    H_MERGE,
    H_RAMP,
    H_RIGHT_LANE,
    H_TUNNEL,
)

ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth",
            "ninth", "tenth", "eleventh", "twelfth")

#: Actions (maneuver_t.ACTION_*) as a driver says them; the first is the TBT grammar's own.
ACTION_PHRASES: dict[int, tuple[str, ...]] = {
    A_STRAIGHT: ("go straight", "continue straight", "drive straight on"),
    A_LEFT: ("turn left", "take the left turn", "make a left turn"),
    A_RIGHT: ("turn right", "take the right turn", "make a right turn"),
    A_UTURN: ("make a U-turn", "turn around"),
    A_KEEP_LEFT: ("keep left", "stay on the left", "bear left"),
    A_KEEP_RIGHT: ("keep right", "stay on the right", "bear right"),
    A_ROUNDABOUT: ("enter the roundabout", "drive into the roundabout"),
}
#: Noun forms after "prepare for" / "get ready for".
ACTION_NOUNS: dict[int, tuple[str, ...]] = {
    A_STRAIGHT: ("the straight crossing",),
    A_LEFT: ("the left turn",),
    A_RIGHT: ("the right turn",),
    A_UTURN: ("the U-turn",),
    A_KEEP_LEFT: ("the left fork",),
    A_KEEP_RIGHT: ("the right fork",),
    A_ROUNDABOUT: ("the roundabout",),
}
#: Supplementary actions (maneuver_t.HINT_*); ``{ord}`` is the exit's ordinal.
HINT_PHRASES: dict[int, tuple[str, ...]] = {
    H_ENTER_HW: ("enter the highway", "get onto the highway", "join the highway"),
    H_EXIT_HW: ("exit the highway", "leave the highway"),
    H_TUNNEL: ("enter the tunnel", "drive into the tunnel"),
    H_LEFT_LANE: ("enter the left turn lane", "move into the left turn lane"),
    H_RIGHT_LANE: ("enter the right turn lane", "move into the right turn lane"),
    H_EXIT: ("take the {ord} exit", "leave the roundabout at the {ord} exit",
             "use the {ord} exit"),
    H_MERGE: ("merge", "merge into the traffic"),
    H_RAMP: ("take the ramp", "use the ramp"),
}
HINT_NOUNS: dict[int, tuple[str, ...]] = {
    H_EXIT: ("the {ord} exit",),
    H_EXIT_HW: ("the highway exit",),
    H_ENTER_HW: ("the highway",),
    H_RAMP: ("the ramp",),
    H_TUNNEL: ("the tunnel",),
    H_MERGE: ("the merge",),
}

# Navigation summary (global planning)
WHEN_PHRASES = ("in about {d} m", "after about {d} m", "in {d} m")
NOW_PHRASES = ("now", "right now")
THEN_MARKERS = ("then", "after that", "afterwards", "next")
NOTHING_PHRASES = ("continue for about {d} m", "follow the road for about {d} m",
                   "there is no maneuver for the next {d} m")
ROUTE_OPENERS = ("the navigation says:", "the route says:", "")

# Decisions (local planning): longitudinal
LONG_PHRASES: dict[str, tuple[str, ...]] = {
    "stop": ("stop", "come to a stop", "brake to a stop"),
    "wait": ("wait", "stay stopped", "remain stopped"),
    "slow": ("slow down", "reduce speed", "decelerate"),
    "keep": ("keep the speed", "keep a steady speed", "hold the speed"),
    "accelerate": ("speed up", "accelerate"),
    "start": ("start moving", "move off", "pull away"),
    "follow": ("follow the lead vehicle", "keep following the lead vehicle"),
    "give_way": ("give way", "yield"),
}
# lateral
LAT_PHRASES: dict[str, tuple[str, ...]] = {
    "keep_lane": ("keep the lane", "stay in our lane", "follow the road"),
    "change_left": ("change to the left lane", "move to the left lane"),
    "change_right": ("change to the right lane", "move to the right lane"),
    "ring": ("drive around the roundabout", "stay on the roundabout"),
}
PREPARE_MARKERS = ("prepare to", "prepare for", "get ready to", "get ready for")
CAUSE_MARKERS = ("because", "since", "as")
NAV_MARKERS = ("navigation", "route")        # a maneuver in a clause with these is navigation

# Scene
VEHICLE_NOUNS = ("car", "vehicle", "truck", "cars", "vehicles")
EGO_WORDS = ("we", "ego", "our", "us")
LIGHT_COLOURS = {"red": "red", "yellow": "yellow", "amber": "yellow", "green": "green"}
STOPPED_WORDS = ("stopped", "standing", "stationary")
MOVING_WORDS = ("moving", "driving")
# (longitudinal, side) of a vehicle -> its phrase; longitudinal ahead|beside|behind, side
# left|centre|right
DIRECTION_PHRASES: dict[tuple[str, str], tuple[str, ...]] = {
    ("ahead", "centre"): ("ahead",),
    ("ahead", "left"): ("ahead on the left",),
    ("ahead", "right"): ("ahead on the right",),
    ("beside", "left"): ("on the left", "beside us on the left"),
    ("beside", "right"): ("on the right", "beside us on the right"),
    ("behind", "centre"): ("behind us", "behind"),
    ("behind", "left"): ("behind on the left",),
    ("behind", "right"): ("behind on the right",),
}
LANE_POSITIONS = ("left", "right", "middle", "only")
COUNT_WORDS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6}

# Sentences, ``{...}`` filled by grounded.py
SCENE_TEMPLATES = {
    "lead": ("The lead vehicle is {d} m ahead in our lane, {state}.",
             "A {noun} is {d} m ahead of us in our lane, {state}.",
             "In our lane, the lead vehicle is {d} m ahead, {state}."),
    "no_lead": ("There is no vehicle ahead in our lane within {d} m.",
                "Our lane is clear for the next {d} m."),
    "other": ("A {noun} is {d} m {dir}{state_opt}.", "There is a {noun} {d} m {dir}{state_opt}."),
    "light": ("The traffic light ahead is {c}, {d} m away.",
              "There is a {c} traffic light {d} m ahead.",
              "The light for our lane is {c}, {d} m ahead."),
    "no_light": ("There is no traffic light ahead.", "No traffic light is ahead."),
    "lane": ("We are in the {pos} lane of {n}.", "We drive in the {pos} lane of {n}."),
    "lane_ord": ("We are in the {ord} lane from the right of {n}.",),
    "only_lane": ("We are in the only lane.", "Our road has one lane in our direction."),
    "ego_moving": ("We are driving at about {v} m/s.", "Our speed is about {v} m/s."),
    "ego_stopped": ("We are stopped.", "We are standing."),
}
VEHICLE_STATES = ("stopped", "moving at {v} m/s")
CAUSE_TEMPLATES = {
    "light": ("because the traffic light ahead is {c}", "for the {c} light {d} m ahead"),
    "lead_stopped": ("because the lead vehicle {d} m ahead is stopped",
                     "for the stopped lead vehicle {d} m ahead"),
    "lead_moving": ("because the lead vehicle is {d} m ahead, moving at {v} m/s",
                    "for the lead vehicle {d} m ahead"),
    "give_way": ("to give way to the traffic", "because we have to give way"),
    "bend": ("for the bend ahead", "because the road bends ahead"),
    "clear": ("because our lane is clear for the next {d} m",
              "as there is no vehicle ahead in our lane within {d} m"),
    "green": ("because the traffic light ahead is green", "as the light ahead is green"),
    "lead_moves": ("as the lead vehicle {d} m ahead is moving at {v} m/s",),
}
LAT_CAUSE_TEMPLATES = ("as the navigation says", "because the route says so", "")
PLAN_PARTS = ("global planning", "local planning", "waypoints")

QUESTIONS: dict[str, tuple[str, ...]] = {
    "plan": ("The current navigation information is: {tbt} Integrate global planning and local "
             "perception to plan the path of the vehicle.",),
    "navigation": ("The current navigation information is: {tbt} What does the navigation tell "
                   "the driver?",
                   "The current navigation information is: {tbt} Summarise the global plan."),
    "scene": ("Describe the lead vehicle, the traffic light and the vehicles that matter, with "
              "their positions.",
              "Which vehicles and traffic lights matter for the ego vehicle, and where are they?"),
    "decision": ("The current navigation information is: {tbt} What should the ego vehicle do "
                 "next, and why?",
                 "The current navigation information is: {tbt} What is the local plan and its "
                 "cause?"),
    "trajectory": ("Give the planned waypoints of the next 4 s as (x, y) in metres, x forward "
                   "and y left, every 0.5 s.",),
}
QUESTION_TYPES = tuple(QUESTIONS)

#: Words that answers may use besides those of the phrase tables (sentence glue).
GLUE_WORDS = ("a", "an", "the", "is", "are", "and", "of", "at", "in", "on", "for", "to", "with",
              "then", "we", "our", "us", "it", "there", "no", "not", "ahead", "behind", "away",
              "left", "right", "lane", "lanes", "road", "light", "traffic", "vehicle", "car",
              "m", "s", "about", "now", "next", "after", "that", "so", "which", "this", "be",
              "planning", "global", "local", "waypoints", "speed", "direction", "one")

# Numbers: distances and speeds are integers, waypoints have one decimal.
INT_RE = re.compile(r"^(0|[1-9][0-9]{0,4})$")
DECIMAL_RE = re.compile(r"^(0|[1-9][0-9]{0,2})\.[0-9]$")
MAX_DECIMAL = 150.0        # [m] a 4 s waypoint at 37.5 m/s
TABLE_INTS = 301           # integers 0..300 (and every TBT number) are table words
ANSWER_MAX_TOKENS = 512    # token ids of an answer are encoded up to this length


def fill_ord(phrase: str, exit_number: int) -> str:
    return phrase.replace("{ord}", ORDINALS[exit_number - 1]) if "{ord}" in phrase else phrase


def _phrase_words(text: str) -> list[str]:
    from sng.models.tokenizer import pre_tokenize
    return [w.lower() for w in pre_tokenize(re.sub(r"\{[a-z_]+\}", " ", text))]


@lru_cache(maxsize=1)
def vocabulary() -> frozenset[str]:
    """Every (lower-cased) word an answer may use; numbers are checked by format instead."""
    from sng import core
    texts: list[str] = [*ORDINALS, *WHEN_PHRASES, *NOW_PHRASES, *THEN_MARKERS, *NOTHING_PHRASES,
                        *ROUTE_OPENERS, *PREPARE_MARKERS, *CAUSE_MARKERS, *NAV_MARKERS,
                        *VEHICLE_NOUNS, *EGO_WORDS, *LIGHT_COLOURS, *STOPPED_WORDS,
                        *MOVING_WORDS, *COUNT_WORDS, *LANE_POSITIONS, *VEHICLE_STATES,
                        *LAT_CAUSE_TEMPLATES,
                        *PLAN_PARTS, *GLUE_WORDS]
    for table in (ACTION_PHRASES, ACTION_NOUNS, HINT_PHRASES, HINT_NOUNS, LONG_PHRASES,
                  LAT_PHRASES, DIRECTION_PHRASES, SCENE_TEMPLATES, CAUSE_TEMPLATES):
        for v in table.values():
            texts.extend(v)
    words = {w for t in texts for w in _phrase_words(t)}
    words.update(w.lower() for w in core.TbtVocabulary())
    return frozenset(w for w in words if w[0].isalpha())


@lru_cache(maxsize=1)
def _tbt_numbers() -> frozenset[int]:
    from sng import core
    return frozenset(int(w) for w in core.TbtVocabulary() if w.isdigit())


def number_ok(token: str) -> bool:
    """A number an answer may write (every one is a token table word): an integer 0..300 or one
    the TBT grammar writes (RoundTbtNumber's values up to 10000), or a decimal with one digit up
    to MAX_DECIMAL."""
    if INT_RE.match(token):
        return int(token) < TABLE_INTS or int(token) in _tbt_numbers()
    return bool(DECIMAL_RE.match(token)) and float(token) <= MAX_DECIMAL


def table_words() -> list[str]:
    """The words of the QA token table, in a fixed order: the TBT vocabulary (as the core spells
    it, case kept), the QA words in both cases of their first letter, punctuation, integers
    0..300, every TBT number, decimals 0.0..150.0."""
    from sng import core
    out: list[str] = []
    seen: set[str] = set()

    def add(w: str) -> None:
        if w not in seen:
            seen.add(w)
            out.append(w)

    for w in core.TbtVocabulary():
        add(w)
    for w in sorted(vocabulary()):
        add(w)
        add(w[0].upper() + w[1:])
    for p in "(),.:;-/%!?":
        add(p)
    for i in range(TABLE_INTS):
        add(str(i))
    for w in core.TbtVocabulary():
        if w.isdigit():
            add(w)
    for i in range(int(MAX_DECIMAL * 10) + 1):
        add(f"{i // 10}.{i % 10}")
    for q in QUESTIONS.values():             # question words (not answer words)
        for t in q:
            from sng.models.tokenizer import pre_tokenize
            for w in pre_tokenize(re.sub(r"\{[a-z_]+\}", " ", t)):
                add(w)
    return out


@lru_cache(maxsize=1)
def token_table() -> dict:
    """The word-level token table of QA text (``sng.models.tokenizer`` format and text rule):
    specials 0..3 (pad, unk, bos, eos), then ``table_words()`` in order; ``max_tokens``
    ANSWER_MAX_TOKENS. Every TBT sentence and every validated answer encodes without unk."""
    from sng.models.tokenizer import PRE_TOKENIZER_RULE
    words = {w: [i + 4] for i, w in enumerate(table_words())}
    return {"max_tokens": ANSWER_MAX_TOKENS, "pad": 0, "unk": 1, "bos": 2, "eos": 3,
            "pre_tokenizer": PRE_TOKENIZER_RULE, "words": words}


def qa_corpus() -> list[str]:
    """Sentences in which every table word occurs (for training a tokenizer on TBT + QA text
    with ``TbtTokenizer.train(tokenizer_corpus() + qa_corpus())``)."""
    words = table_words()
    return [" ".join(words[i:i + 64]) for i in range(0, len(words), 64)]
