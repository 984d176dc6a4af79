"""The world's dataset (sng.world.dataset.SampleDataset) turned into model inputs.

Feature side (what the planner sees): TBT ids from the SNG core's text, the navigation path
(noised in training when ``data.path_noise``), the NAVSIM command, the preprocessed front image,
ego state. Target / evaluation side, never fed to the model: the expert future, the route
centerline in the ego frame (90 m window) and whether the sample is at a junction/roundabout.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import torch

import sng

from sng.models.config import ModelConfig
from sng.models.preprocess import decode_jpeg_rgb, preprocess_image, preprocessing_spec
from sng.models.tokenizer import TableEncoder
from sng.sample import Sample
from sng.training.tbt_corpus import tokenizer_corpus

ROUTE_WINDOW_M = (-10.0, 80.0)   # [m] route window around the ego kept for route metrics
ROUTE_POINTS = 91                # [-] 1 m resampling of that window
JUNCTION_TAGS = ("turn", "roundabout")


def to_ego(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """World points (n, 2) -> ego frame of pose (x, y, yaw)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    d = points - pose[:2]
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=-1)


class FeatureTransform:
    """Sample -> dict of tensors (model inputs + targets). Picklable for DataLoader workers."""

    def __init__(self, cfg: ModelConfig, token_table: dict, path_noise: bool) -> None:
        self.cfg = cfg
        self.encoder = TableEncoder(token_table)
        self.image_spec = preprocessing_spec(cfg.vision)
        self.path_noise = path_noise

    def __call__(self, sample: Sample, image: np.ndarray | None = None,
                 noise_seed: int | None = None) -> dict[str, torch.Tensor]:
        """``image``: the preprocessed (3, H, W) float32 front image, instead of decoding
        ``sample.image_front`` (the training cache); ``noise_seed``: the path-noise seed
        (default: drawn from torch's RNG)."""
        from sng import core
        cfg = self.cfg
        route = core.Route(np.asarray(sample.route_xy, np.float64),
                           np.asarray(sample.maneuvers, np.float64))
        params = core.SngParams(num_points=cfg.num_path_points, spacing_m=cfg.path_spacing_m)
        if self.path_noise:
            params.noise = core.PathNoise(enabled=True)
        speed = float(np.hypot(sample.ego_state[0], sample.ego_state[1]))
        seed = 0
        if self.path_noise:
            seed = (int(torch.randint(0, 2 ** 62, ()).item()) if noise_seed is None
                    else int(noise_seed))
        out = core.ComputeSngBatch(route, np.asarray(sample.ego_pose, np.float64)[None],
                                   np.array([speed]), params,
                                   s_hints=np.array([sample.route_s]), noise_seed=seed)
        ids, mask = self.encoder.encode(out["text"][0])
        s0 = float(out["s"][0])
        window = np.clip(np.linspace(s0 + ROUTE_WINDOW_M[0], s0 + ROUTE_WINDOW_M[1],
                                     ROUTE_POINTS), 0.0, route.length)
        route_ego = to_ego(route.PointsAt(window), np.asarray(sample.ego_pose, np.float64))
        if image is None:
            image = preprocess_image(decode_jpeg_rgb(sample.image_front, self.image_spec),
                                     self.image_spec)
        return {
            "tbt_ids": torch.tensor(ids, dtype=torch.int64),
            "tbt_mask": torch.tensor(mask, dtype=torch.bool),
            "path": torch.tensor(out["path"][0], dtype=torch.float32),
            "path_mask": torch.tensor(out["mask"][0], dtype=torch.float32),
            "command": torch.tensor(int(out["command"][0]), dtype=torch.int64),
            "image": torch.from_numpy(image),
            "ego": torch.tensor(sample.ego_state, dtype=torch.float32),
            "future": torch.tensor(sample.future, dtype=torch.float32),
            "route_ego": torch.tensor(route_ego, dtype=torch.float32),
            "junction": torch.tensor(any(t in sample.tags for t in JUNCTION_TAGS)),
        }


class _Subset(torch.utils.data.Dataset):
    """The first ``n`` samples spread evenly over a dataset (deterministic)."""

    def __init__(self, base: torch.utils.data.Dataset, n: int) -> None:
        self.base = base
        n = min(n, len(base))
        self.index = np.linspace(0, len(base) - 1, n).round().astype(int) if n else None

    def __len__(self) -> int:
        return len(self.index) if self.index is not None else len(self.base)

    def __getitem__(self, i: int) -> dict:
        return self.base[int(self.index[i]) if self.index is not None else i]


def data_hash(root: str | Path) -> str:
    """sha256 of the dataset's manifest.json (it lists every shard with its counts)."""
    return "sha256:" + hashlib.sha256((Path(root) / "manifest.json").read_bytes()).hexdigest()


def build(cfg: dict, mcfg: ModelConfig) -> tuple:
    """(train, val, tokenizer, data hash) over the world dataset at ``cfg["data"]["root"]``."""
    from sng.world.dataset import SampleDataset
    data = cfg["data"]
    root = sng.repo_path(data["root"])
    from sng.training.trainer import tbt_tokenizer
    tokenizer = tbt_tokenizer(cfg, mcfg, tokenizer_corpus(seed=0))
    table = tokenizer.token_table()
    train = SampleDataset(root, "train", FeatureTransform(mcfg, table, bool(data["path_noise"])))
    val = SampleDataset(root, data["val_split"], FeatureTransform(mcfg, table, False))
    if len(train) == 0 or len(val) == 0:
        raise ValueError(f"data.root {str(root)!r}: train ({len(train)}) or {data['val_split']} "
                         f"({len(val)}) split is empty")
    return (_Subset(train, int(data["max_train_samples"])),
            _Subset(val, int(data["max_val_samples"])), tokenizer, data_hash(root))
