"""A synthetic dataset in the model's input format, for tests and smoke runs (no world needed).

Each item drives along a circular arc of random curvature at a random speed: the navigation path
samples the arc at the configured spacing, the target future follows it at constant speed, so a
planner that reads the path (or the TBT ids, which encode the curvature sign) can learn it.
With ``cfg.lights`` a third of the items have a red light ahead (the ``lights`` input) and their
future stops at its stop line.
"""

from __future__ import annotations

import numpy as np
import torch
from torch.utils.data import Dataset

from sng.enums import Command
from sng.models.config import ModelConfig
from sng.models.planner import camera_input


def _arc(kappa: float, s: np.ndarray) -> np.ndarray:
    """Points (len(s), 3) x, y, yaw at arc length s on a circle of curvature kappa."""
    yaw = kappa * s
    if abs(kappa) < 1e-6:
        return np.stack([s, np.zeros_like(s), yaw], axis=-1)
    return np.stack([np.sin(yaw) / kappa, (1 - np.cos(yaw)) / kappa, yaw], axis=-1)


# A few sentences in the TBT grammar (sng core README "TBT text") so that synthetic runs carry a
# tokenizer and can be exported; real runs train the tokenizer on the core's full vocabulary.
SYNTHETIC_CORPUS = (
    "In 35 m (4 s), enter the roundabout and take the third exit. Then turn left.",
    "Continue for 250 m (20 s).",
    "In 5 m (1 s), make a U-turn.",
    "In 100 m (9 s), keep right and enter the highway. Then go straight.",
    "In 60 m (6 s), enter the right turn lane and turn right.",
)


class SyntheticDataset(Dataset):
    def __init__(self, cfg: ModelConfig, size: int, seed: int = 0) -> None:
        if size < 1:
            raise ValueError(f"size: {size} < 1")
        self.cfg, self.size, self.seed = cfg, size, seed

    def __len__(self) -> int:
        return self.size

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        if not 0 <= index < self.size:
            raise IndexError(f"index {index} outside [0, {self.size})")
        rng = np.random.default_rng([self.seed, index])
        cfg = self.cfg
        kappa = rng.choice([-1.0, 0.0, 1.0]) * rng.uniform(0.01, 0.05)
        speed = rng.uniform(2.0, 12.0)
        n, spacing, length = cfg.num_path_points, cfg.path_spacing_m, cfg.decoder.max_text_tokens
        path = _arc(kappa, spacing * np.arange(1, n + 1))[:, :2]
        travel = speed * 0.5 * np.arange(1, 9)
        lights = np.array([0.0, 0.0, 0.0, 1.0], np.float32)        # no light ahead
        if cfg.lights and rng.random() < 1 / 3:
            ahead_m = rng.uniform(5.0, 40.0)
            lights = np.array([1.0, 0.0, 0.0, ahead_m / 80.0], np.float32)
            travel = np.minimum(travel, ahead_m)
        future = _arc(kappa, travel)
        ids = np.zeros(length, dtype=np.int64)
        n_text = int(rng.integers(4, length))
        ids[:n_text] = rng.integers(4, cfg.decoder.vocab_size, n_text)
        ids[1] = 4 + int(np.sign(kappa)) + 1       # word encoding the turn direction
        ids[0] = 2
        mask = np.arange(length) < n_text
        command = int(Command.FORWARD if kappa == 0 else (Command.LEFT if kappa > 0
                                                          else Command.RIGHT))
        image = rng.standard_normal((3, cfg.vision.image_height, cfg.vision.image_width))
        ego = np.array([speed, 0.0, rng.normal(0, 0.3), speed ** 2 * kappa])
        route = _arc(kappa, np.linspace(-10.0, 80.0, 91))[:, :2]
        extra = {camera_input(c): torch.tensor(rng.standard_normal(image.shape),
                                               dtype=torch.float32) for c in cfg.cameras[1:]}
        return {
            **extra,
            "tbt_ids": torch.from_numpy(ids), "tbt_mask": torch.from_numpy(mask),
            "path": torch.tensor(path, dtype=torch.float32),
            "path_mask": torch.ones(n, dtype=torch.float32),
            "command": torch.tensor(command, dtype=torch.int64),
            "image": torch.tensor(image, dtype=torch.float32),
            "ego": torch.tensor(ego, dtype=torch.float32),
            "future": torch.tensor(future, dtype=torch.float32),
            "route_ego": torch.tensor(route, dtype=torch.float32),
            "junction": torch.tensor(kappa != 0.0),
            **({"lights": torch.from_numpy(lights)} if cfg.lights else {}),
        }
