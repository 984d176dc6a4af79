"""Scenes for open-loop evaluation from a dataset written by the world (sng-world)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sng.eval.scene import Scene
from sng.sample import Sample


def load_scenes(root: Path, split: str = "val",
                limit: int | None = None) -> tuple[list[Scene], list[Sample]]:
    """Scenes (and their samples) of one split; `limit` takes that many spread evenly."""
    from sng.world.dataset import SampleDataset

    ds = SampleDataset(root, split)
    n = len(ds)
    if n == 0:
        raise ValueError(f"{root}: split {split!r} has no samples")
    if limit is not None and limit < 1:
        raise ValueError(f"--limit must be >= 1, got {limit}")
    idx = (np.linspace(0, n - 1, min(limit, n)).round().astype(int) if limit
           else np.arange(n))
    samples = [ds[int(i)] for i in idx]
    return [Scene.from_sample(s) for s in samples], samples
