"""TBT sentences from the SNG core's grammar: the tokenizer's training text and random test TBTs."""

from __future__ import annotations

import numpy as np

MAX_ROUNDABOUT_EXIT = 12   # [-] the core's kMaxRoundaboutExit
HINT_TAKE_ROUNDABOUT_EXIT = 7


def _core():
    try:
        from sng import core
    except ImportError as e:   # the C++ module is built by scripts/setup.sh
        raise ImportError("sng.core (the SNG core bindings) is needed for TBT text: run "
                          "scripts/setup.sh first") from e
    return core


def random_tbts(n: int, seed: int) -> list[str]:
    """``n`` TbtText sentences of random valid TBTs (distances/times up to 12 km / 20 min)."""
    core = _core()
    rng = np.random.default_rng(seed)
    texts = []
    for _ in range(n):
        hint = int(rng.integers(1, 10))
        exit_number = int(rng.integers(1, MAX_ROUNDABOUT_EXIT + 1)) if (
            hint == HINT_TAKE_ROUNDABOUT_EXIT) else 0
        distance = float(rng.choice([rng.uniform(0, 20), rng.uniform(0, 300),
                                     rng.uniform(0, 12000)]))
        tbt = core.Tbt(current_action=core.Action(int(rng.integers(1, 9))), distance_m=distance,
                       time_s=distance / float(rng.uniform(0.5, 30.0)),
                       next_action=core.Action(int(rng.integers(1, 9))), hint=core.Hint(hint),
                       exit_number=exit_number)
        texts.append(core.TbtText(tbt))
    return texts


def tokenizer_corpus(seed: int = 0, sentences: int = 2000) -> list[str]:
    """Every word of the core's TBT vocabulary once, plus random sentences."""
    core = _core()
    return [" ".join(core.TbtVocabulary()), *random_tbts(sentences, seed)]


#: Every number TbtText can write (RoundTbtNumber's 65 values, cpp/sng/README.md "TBT text").
TBT_NUMBERS = (tuple(range(11)) + tuple(range(15, 100, 5)) + tuple(range(100, 1000, 50))
               + tuple(range(1000, 10001, 500)))


def covering_tbts() -> list[str]:
    """Sentences in which every whitespace-led word TbtText can write occurs at least once: each
    number as distance and time in both templates, and every (current action, next action, hint,
    exit) combination. A word of the grammar depends on one field and its place only, so a table
    that encodes these sentences encodes every TBT sentence."""
    core = _core()
    texts = []
    for n in TBT_NUMBERS:
        for action in (1, 3):     # none -> "Continue for D m (T s).", turn left -> "In D m (T s), "
            texts.append(core.TbtText(core.Tbt(
                current_action=core.Action(action), distance_m=float(n), time_s=float(n),
                next_action=core.Action(1), hint=core.Hint(1), exit_number=0)))
    for current in range(1, 9):
        for nxt in range(1, 9):
            for hint in range(1, 10):
                exits = range(1, MAX_ROUNDABOUT_EXIT + 1) if hint == HINT_TAKE_ROUNDABOUT_EXIT \
                    else (0,)
                for exit_number in exits:
                    texts.append(core.TbtText(core.Tbt(
                        current_action=core.Action(current), distance_m=35.0, time_s=4.0,
                        next_action=core.Action(nxt), hint=core.Hint(hint),
                        exit_number=exit_number)))
    return texts
