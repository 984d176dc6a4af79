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
