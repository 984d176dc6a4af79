"""TBT sentences from the SNG core's grammar: the tokenizer's training text and random test TBTs."""

from __future__ import annotations

import numpy as np

from sng import core
from sng.enums import Action, Hint
from sng.qa.phrases import qa_corpus

MAX_ROUNDABOUT_EXIT = core.kMaxRoundaboutExit   # [-]
# the values a TBT can carry (UNKNOWN is not sayable): 1..8 actions, 1..9 hints
ACTIONS = range(Action.NONE, max(Action) + 1)
HINTS = range(Hint.NONE, max(Hint) + 1)


def _random_hint(rng: np.random.Generator) -> tuple[int, int]:
    hint = int(rng.integers(HINTS.start, HINTS.stop))
    exit_number = int(rng.integers(1, MAX_ROUNDABOUT_EXIT + 1)) if (
        hint == Hint.TAKE_ROUNDABOUT_EXIT) else 0
    return hint, exit_number


def random_tbts(n: int, seed: int) -> list[str]:
    """``n`` TbtText sentences of random valid TBTs (distances/times up to 12 km / 20 min, about
    one in eight closer than 1 s: "Now, ..."), hints on the current and the next maneuver."""
    rng = np.random.default_rng(seed)
    texts = []
    for _ in range(n):
        hint, exit_number = _random_hint(rng)
        next_hint, next_exit = _random_hint(rng) if rng.random() < 0.5 else (Hint.NONE, 0)
        distance = float(rng.choice([rng.uniform(0, 20), rng.uniform(0, 300),
                                     rng.uniform(0, 12000)]))
        tbt = core.Tbt(current_action=core.Action(int(rng.integers(ACTIONS.start, ACTIONS.stop))),
                       distance_m=distance, time_s=distance / float(rng.uniform(0.5, 30.0)),
                       next_action=core.Action(int(rng.integers(ACTIONS.start, ACTIONS.stop))),
                       hint=core.Hint(hint),
                       exit_number=exit_number, next_hint=core.Hint(next_hint),
                       next_exit_number=next_exit)
        texts.append(core.TbtText(tbt))
    return texts


def tokenizer_corpus(seed: int = 0, sentences: int = 2000, qa: bool = False) -> list[str]:
    """Every word of the core's TBT vocabulary once, plus random sentences; with ``qa`` also
    every word of the SNG-QA token table (``sng.qa.phrases.qa_corpus``): one table for TBT and
    QA text (a QA model's tokenizer)."""
    corpus = [" ".join(core.TbtVocabulary()), *random_tbts(sentences, seed)]
    if qa:
        corpus += qa_corpus()
    return corpus


#: Every number TbtText can write (RoundTbtNumber's 65 values, cpp/sng/README.md "TBT text").
TBT_NUMBERS = (tuple(range(11)) + tuple(range(15, 100, 5)) + tuple(range(100, 1000, 50))
               + tuple(range(1000, 10001, 500)))


def _hints() -> list[tuple[int, int]]:
    """Every (hint, exit number) pair the grammar can say."""
    return [(h, e) for h in HINTS
            for e in (range(1, MAX_ROUNDABOUT_EXIT + 1) if h == Hint.TAKE_ROUNDABOUT_EXIT
                      else (0,))]


def covering_tbts() -> list[str]:
    """Sentences in which every whitespace-led word TbtText can write occurs at least once: each
    number as distance and time in both timed templates, every (current action, hint, exit)
    combination, at 4 s and "now", and every (next action, next hint, next exit) combination. A
    word of the grammar depends on one field and its place only (the current maneuver's phrase,
    its hint, the next one's, its hint), so a table that encodes these sentences encodes every
    TBT sentence."""
    texts = []
    for n in TBT_NUMBERS:
        # none -> "Continue for D m (T s).", turn left -> "In D m (T s), "
        for action in (Action.NONE, Action.TURN_LEFT):
            texts.append(core.TbtText(core.Tbt(
                current_action=core.Action(int(action)), distance_m=float(n), time_s=float(n),
                next_action=core.Action(int(Action.NONE)), hint=core.Hint(int(Hint.NONE)),
                exit_number=0)))
    for current in ACTIONS:
        for hint, exit_number in _hints():
            for time_s in (4.0, 0.5):
                texts.append(core.TbtText(core.Tbt(
                    current_action=core.Action(int(current)), distance_m=35.0, time_s=time_s,
                    next_action=core.Action(int(Action.NONE)), hint=core.Hint(hint),
                    exit_number=exit_number)))
    for nxt in ACTIONS:
        for hint, exit_number in _hints():
            texts.append(core.TbtText(core.Tbt(
                current_action=core.Action(int(Action.TURN_LEFT)), distance_m=35.0, time_s=4.0,
                next_action=core.Action(int(nxt)), hint=core.Hint(int(Hint.NONE)), exit_number=0,
                next_hint=core.Hint(hint), next_exit_number=exit_number)))
    return texts
