"""The world's dataset (sng.world.dataset.SampleDataset) turned into model inputs.

Feature side (what the planner sees), from the feature builder (``sng.features``, C++): TBT ids
from the SNG core's text, the navigation path (noised in training when ``data.path_noise``), the
NAVSIM command, the preprocessed front image, ego state, and (``model.lights``) the traffic-light
channels from the sample's lights. Target / evaluation side, never fed to
the model: the expert future, the route centerline in the ego frame (90 m window) and whether
the sample is at a junction/roundabout.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import torch

from sng import core
from sng.features import DROPS, FeatureBuilder, drop_navigation
from sng.geometry import world_to_ego
from sng.models.config import ModelConfig
from sng.models.planner import camera_input
from sng.sample import Sample, light_observations

ROUTE_WINDOW_M = (-10.0, 80.0)   # [m] route window around the ego kept for route metrics
ROUTE_POINTS = 91                # [-] 1 m resampling of that window
JUNCTION_TAGS = ("turn", "roundabout")


class FeatureTransform:
    """Sample -> dict of tensors (model inputs + targets). Picklable for DataLoader workers.

    The model inputs come from the feature builder (``sng.features.FeatureBuilder``, the C++ code
    the runtime and the evaluation run); with ``path_noise`` each call draws its own noise seed
    (torch's generator, so DataLoader workers differ and ``torch.manual_seed`` reproduces it)."""

    def __init__(self, cfg: ModelConfig, token_table: dict, path_noise: bool,
                 nav_dropout: float = 0.0, hold_at_red: bool = False) -> None:
        if not 0.0 <= nav_dropout <= 1.0:
            raise ValueError(f"data.nav_dropout: {nav_dropout!r} is outside [0, 1]")
        if hold_at_red and not cfg.lights:
            raise ValueError("data.hold_at_red: needs model.lights (the target follows the "
                             "light input)")
        # training targets at a red light (hold_at_red_future): the expert's future as if the
        # light stayed red, since when it turns green is not in the input
        self.hold_at_red = hold_at_red
        self.cfg = cfg
        self.token_table = token_table
        self.builder = FeatureBuilder.from_model_config(cfg, token_table, path_noise)
        self.image_spec = self.builder.metadata["image_preprocessing"]   # the metadata block
        self.path_noise = path_noise
        # navigation dropout (only for the full SNG, path + TBT): with this probability one of
        # the two parts is removed (sng.features.drop_navigation, half path, half text) so that
        # each alone steers the plan; off at validation (a transform of its own)
        self.nav_dropout = nav_dropout if cfg.navigation == "path_tbt" else 0.0

    def drop_of(self, noise_seed: int | None) -> str:
        """The navigation part this item drops ("none", "path", "text"): a function of its
        noise seed (so resumed runs draw the same), "none" without a seed or dropout."""
        if not self.nav_dropout or noise_seed is None:
            return "none"
        u = np.random.default_rng([int(noise_seed), 0x5D0]).random()
        if u >= self.nav_dropout:
            return "none"
        return DROPS[1] if u < self.nav_dropout / 2 else DROPS[2]

    def __call__(self, sample: Sample, image: np.ndarray | None = None,
                 noise_seed: int | None = None,
                 extra_images: dict[str, np.ndarray] | None = None) -> dict[str, torch.Tensor]:
        """``image``: the front image instead of ``sample.image_front`` (the training cache):
        uint8 (H, W, 3) RGB at the model resolution (the builder normalises it) or the
        preprocessed (3, H, W) float32 (used as is); ``sample.image_front`` itself may be JPEG
        bytes or such a uint8 array. ``extra_images``: the same for the model's other cameras
        (camera name -> uint8 RGB; default ``sample.image_<camera>``). ``noise_seed``: the
        path-noise and navigation-dropout seed (default: drawn from torch's RNG)."""
        route = core.Route(np.asarray(sample.route_xy, np.float64),
                           np.asarray(sample.maneuvers, np.float64))
        pose = np.asarray(sample.ego_pose, np.float64)
        seed = 0
        if self.path_noise or self.nav_dropout:
            seed = (int(torch.randint(0, 2 ** 62, ()).item()) if noise_seed is None
                    else int(noise_seed))
        preprocessed = image is not None and np.asarray(image).dtype == np.float32
        f = self.builder.build(route, pose, np.asarray(sample.ego_state, np.float64),
                               s_hint=float(sample.route_s),
                               image=None if preprocessed else (
                                   sample.image_front if image is None else image),
                               noise_seed=seed,
                               lights=(light_observations(sample.traffic_lights)
                                       if self.cfg.lights else None))
        if preprocessed:
            spec = self.builder.image_spec
            if np.shape(image) != (3, spec.height, spec.width):
                raise ValueError(f"image: expected (3, {spec.height}, {spec.width}) float32, got "
                                 f"{np.shape(image)}")
            f["image"] = np.asarray(image)
        f = drop_navigation(f, self.drop_of(seed if self.nav_dropout else None),
                            self.token_table)
        extra = {}
        for cam in self.cfg.cameras[1:]:
            src = (extra_images or {}).get(cam)
            if src is None:
                src = getattr(sample, f"image_{cam}", None)
            if src is None:
                raise ValueError(f"sample {sample.scene_id}@{sample.t:.1f}: no image_{cam} "
                                 f"(model.cameras={list(self.cfg.cameras)}; generate the data "
                                 "with that camera)")
            extra[camera_input(cam)] = torch.from_numpy(self.builder.image(src))
        s0 = float(f["sng"].localization.s)
        window = np.clip(np.linspace(s0 + ROUTE_WINDOW_M[0], s0 + ROUTE_WINDOW_M[1],
                                     ROUTE_POINTS), 0.0, route.length)
        route_ego = world_to_ego(np.asarray(route.PointsAt(window)), pose)
        future = np.asarray(sample.future, np.float64)
        if self.hold_at_red:
            future = hold_at_red_future(future, f["lights"],
                                        float(self.builder.light_params["range_m"]))
        return {
            "tbt_ids": torch.from_numpy(f["tbt_ids"]),
            "tbt_mask": torch.from_numpy(f["tbt_mask"]),
            "path": torch.from_numpy(f["path"]),
            "path_mask": torch.from_numpy(f["path_mask"]),
            "command": torch.tensor(int(f["command"]), dtype=torch.int64),
            "image": torch.from_numpy(f["image"]),
            "ego": torch.from_numpy(f["ego"]),
            "future": torch.tensor(future, dtype=torch.float32),
            "route_ego": torch.tensor(route_ego, dtype=torch.float32),
            "junction": torch.tensor(any(t in sample.tags for t in JUNCTION_TAGS)),
            **extra,
            **({"lights": torch.from_numpy(f["lights"])} if self.cfg.lights else {}),
        }


#: [m] how far before the red light's stop line (from the nose) a held target stops
HOLD_MARGIN_M = 1.0


def hold_at_red_future(future: np.ndarray, lights: np.ndarray, range_m: float) -> np.ndarray:
    """The expert's future (T, 3) [x, y, yaw] ego frame, held before a red light's stop line:
    with the light channels ``lights`` (4,) showing red ``ahead_m`` = lights[3] * range_m from the
    nose, the poses past arc length ahead_m - HOLD_MARGIN_M along the future's own path (from
    the rear axle at the origin) are moved back to that arc length. The expert drives on when
    the light turns green, which the input cannot tell (it shows the light now, not when it
    changes); the held target is the plan a 2 Hz planner makes for the light as it is. Other
    futures (no red light, or one it does not reach) are returned unchanged."""
    if not lights[0] > 0.5:
        return future
    stop = max(0.0, float(lights[3]) * range_m - HOLD_MARGIN_M)
    pts = np.vstack([[0.0, 0.0], future[:, :2]])
    seg = np.hypot(*np.diff(pts, axis=0).T)
    s = np.cumsum(seg)                                           # (T,) arc length of each pose
    if not s[-1] > stop:
        return future
    out = future.copy()
    k0 = int(np.searchsorted(s, stop, side="right"))             # first pose past the stop
    prev_s = s[k0 - 1] if k0 > 0 else 0.0
    frac = 0.0 if seg[k0] <= 0 else (stop - prev_s) / seg[k0]
    held = pts[k0] + frac * (pts[k0 + 1] - pts[k0])
    yaw = future[k0 - 1, 2] if k0 > 0 else 0.0
    out[k0:, :2] = held
    out[k0:, 2] = yaw
    return out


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
