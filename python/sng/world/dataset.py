"""PyTorch ``Dataset`` over a generated dataset folder (manifest.json + split/shard-*.sng +
maps/), and the map a sample references (``map_file``)."""

from __future__ import annotations

import bisect
import json
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch.utils.data

from sng.sample import Sample
from sng.world import maps
from sng.world.shards import ShardReader

SPLITS = ("train", "val", "test")


def load_manifest(root: str | Path) -> dict:
    path = Path(root) / "manifest.json"
    if not path.is_file():
        raise ValueError(f"{path}: no manifest (dataset missing or still being generated)")
    return json.loads(path.read_text())


@lru_cache(maxsize=16)
def _map_ids(maps_dir: Path, listing: tuple) -> dict[str, Path]:
    """Map id -> file of the SUMO networks in maps_dir (``listing``: names, sizes and times of
    its files, so that a changed folder is hashed again)."""
    return {maps.map_id(maps_dir / name): maps_dir / name for name, _, _ in listing}


def map_file(root: str | Path, map_id: str) -> Path:
    """The SUMO network of the dataset at ``root`` whose content-hash id is ``map_id``
    (``Sample.map_id``, ``sng.world.maps.map_id``): a file in its ``maps/``."""
    maps_dir = Path(root).resolve() / "maps"
    files = sorted(maps_dir.glob("*.net.xml")) if maps_dir.is_dir() else []
    listing = tuple((f.name, f.stat().st_size, f.stat().st_mtime_ns) for f in files)
    found = _map_ids(maps_dir, listing).get(map_id)
    if found is None:
        raise ValueError(f"{root}: no map with id {map_id!r} in maps/ ({len(files)} maps there; "
                         "a sample references it: the dataset is incomplete or was altered)")
    return found


class SampleDataset(torch.utils.data.Dataset):
    """Samples of one split. ``transform`` turns a ``Sample`` into what the caller's batches hold
    (default: the Sample itself; use ``collate_fn=list_collate`` with a DataLoader then)."""

    def __init__(self, root: str | Path, split: str = "train",
                 transform: Callable[[Sample], Any] | None = None):
        if split not in SPLITS:
            raise ValueError(f"split: unknown {split!r}; known: {SPLITS}")
        self.root = Path(root)
        self.manifest = load_manifest(self.root)
        self.shards = [ShardReader(self.root / s["path"]) for s in self.manifest["shards"]
                       if s["split"] == split]
        self._cum = np.cumsum([0] + [len(s) for s in self.shards]).tolist()
        self.transform = transform

    def __len__(self) -> int:
        return self._cum[-1]

    def __getitem__(self, i: int) -> Any:
        if not 0 <= i < len(self):
            raise IndexError(f"sample {i} out of range [0, {len(self)})")
        k = bisect.bisect_right(self._cum, i) - 1
        sample = self.shards[k][i - self._cum[k]]
        return self.transform(sample) if self.transform else sample


def list_collate(batch: list) -> list:
    return batch


def decode_image(jpeg: bytes) -> np.ndarray:
    """RGB uint8 (H, W, 3) from the JPEG bytes of a sample."""
    img = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
    if img is None:
        raise ValueError("image: not decodable JPEG bytes")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
