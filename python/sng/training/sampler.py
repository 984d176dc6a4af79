"""The training order: batches that are a function of (seed, epoch, rank) only, so that a run
resumed at batch k of an epoch sees exactly the batches an uninterrupted run would.

Each epoch draws one global order of ``n`` sample positions from ``np.random.default_rng([seed,
epoch])``: a permutation, or with ``weights`` ``n`` draws with replacement (balanced sampling).
Rank r of w takes ``order[r::w]`` cut to ``n // w``; that is split into batches of
``batch_size`` (the last, partial one dropped, unless a rank has fewer than one batch: then its
one partial batch). Items are ``(position, epoch)`` so that a split can draw the epoch's path
noise (data.py).

Balanced by maneuver tag (``data.balance: tags``): a sample's class is the first of its tags in
``BALANCE_PRIORITY`` (the world's tag order, junction maneuvers first; tags not listed there come
after it, alphabetically), or ``none`` when untagged; its weight is count(class) ** -power, so
with power 1 every class is drawn equally often, with 0.5 a class's share is proportional to the
square root of its count. ``data.balance_first`` lists tags that rank before that order.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator

import numpy as np

from sng.sample import TAGS

BALANCE_PRIORITY = TAGS
BALANCES = ("none", "tags")


class EpochBatchSampler:
    def __init__(self, n: int, batch_size: int, seed: int, rank: int = 0, world: int = 1,
                 weights: np.ndarray | None = None) -> None:
        if n < 1:
            raise ValueError(f"sampler: {n} samples (need >= 1)")
        if batch_size < 1:
            raise ValueError(f"train.batch_size: {batch_size} < 1")
        if not 0 <= rank < world:
            raise ValueError(f"sampler: rank {rank} outside [0, {world})")
        if weights is not None:
            weights = np.asarray(weights, np.float64)
            if weights.shape != (n,) or not np.all(np.isfinite(weights)) or np.any(
                    weights < 0) or weights.sum() <= 0:
                raise ValueError(f"sampler: weights must be {n} finite values >= 0 with a "
                                 f"positive sum")
            weights = weights / weights.sum()
        self.n, self.batch_size, self.seed = n, batch_size, seed
        self.rank, self.world, self.weights = rank, world, weights
        self.epoch, self.start_batch = 0, 0

    def set_epoch(self, epoch: int, start_batch: int = 0) -> None:
        """The next iteration yields the batches of ``epoch`` from batch ``start_batch`` on."""
        self.epoch, self.start_batch = int(epoch), int(start_batch)

    def order(self, epoch: int) -> np.ndarray:
        """This rank's sample positions of ``epoch`` (all its batches, in order)."""
        rng = np.random.default_rng([int(self.seed), int(epoch)])
        if self.weights is None:
            order = rng.permutation(self.n)
        else:
            order = rng.choice(self.n, size=self.n, replace=True, p=self.weights)
        return order[self.rank::self.world][:self.n // self.world]

    def __len__(self) -> int:
        per_rank = self.n // self.world
        return per_rank // self.batch_size if per_rank >= self.batch_size else 1

    def __iter__(self) -> Iterator[list[tuple[int, int]]]:
        order = self.order(self.epoch)
        bs = min(self.batch_size, len(order))
        for b in range(self.start_batch, len(self)):
            yield [(int(i), self.epoch) for i in order[b * bs:(b + 1) * bs]]


def maneuver_class(tags: list[str], first: tuple[str, ...] = ()) -> str:
    """The balancing class of a sample's tags (module docstring); the tags of ``first``
    (data.balance_first) rank before BALANCE_PRIORITY."""
    if not tags:
        return "none"
    known = [t for t in (*first, *BALANCE_PRIORITY) if t in tags]
    return known[0] if known else min(tags)


def balance_weights(tags: list[list[str]], power: float = 1.0,
                    first: tuple[str, ...] = ()) -> tuple[np.ndarray, dict]:
    """Per-sample weights (n,) and {class: (count, share of draws)}; ``first``: tags that
    rank before BALANCE_PRIORITY (a red_light sample at a turn counts as red_light)."""
    if not 0.0 <= power <= 1.0:
        raise ValueError(f"data.balance_power: {power} outside [0, 1]")
    unknown = [t for t in first if t not in TAGS]
    if unknown:
        raise ValueError(f"data.balance_first: {unknown} are not tags (known: {list(TAGS)})")
    classes = [maneuver_class(t, tuple(first)) for t in tags]
    counts = Counter(classes)
    w = np.array([counts[c] ** -power for c in classes], np.float64)
    total = w.sum()
    share = {c: (k, float(k * k ** -power / total)) for c, k in sorted(counts.items())}
    return w, share
