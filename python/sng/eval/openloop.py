"""Open-loop displacement errors of ego-frame plans against the expert future, and the small
dataset that ``sng-eval openloop --map`` generates from a user map before scoring it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sng.sample import FUTURE_DT_S, FUTURE_POSES


def l2_errors(plans: np.ndarray, experts: np.ndarray) -> np.ndarray:
    """(N, 8) Euclidean distance [m] between plan and expert positions at each pose."""
    plans = np.asarray(plans, dtype=float).reshape(-1, FUTURE_POSES, 3)
    experts = np.asarray(experts, dtype=float).reshape(-1, FUTURE_POSES, 3)
    if plans.shape != experts.shape:
        raise ValueError(f"plans {plans.shape} and experts {experts.shape} must match")
    for name, a in (("plans", plans), ("experts", experts)):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} contains NaN or inf")
    return np.linalg.norm(plans[..., :2] - experts[..., :2], axis=-1)


def openloop_l2(plans: np.ndarray, experts: np.ndarray) -> dict[str, float]:
    """L2 at 1, 2 and 3 s (the error of the pose at that time, ST-P3 style), their mean, and
    Bench2Drive's Avg. L2 (mean over the 2 Hz poses of the first 2 s: 0.5, 1.0, 1.5, 2.0 s)."""
    err = l2_errors(plans, experts)
    if len(err) == 0:
        return {k: float("nan") for k in ("l2_1s", "l2_2s", "l2_3s", "l2_avg", "b2d_avg_l2")}
    idx = {s: round(s / FUTURE_DT_S) - 1 for s in (1.0, 2.0, 3.0)}
    out = {f"l2_{int(s)}s": float(err[:, i].mean()) for s, i in idx.items()}
    out["l2_avg"] = float(np.mean([out["l2_1s"], out["l2_2s"], out["l2_3s"]]))
    out["b2d_avg_l2"] = float(err[:, : round(2.0 / FUTURE_DT_S)].mean())
    return out


MAP_DATASET_DIR = "dataset"  # the folder under --out that `openloop --map` generates into


def generate_map_dataset(map_path: str, out_dir: Path, scenes: int, seed: int,
                         scenes_per_map: int, duration_s: float, vehicles: int,
                         min_route_m: float, max_route_m: float,
                         families: tuple[str, ...] | None, workers: int,
                         progress: bool = False) -> Path:
    """A small seeded dataset of a user map (a SUMO / OSM file or a folder of them), written by
    the world's generator (``sng.world.generate``) into ``out_dir / MAP_DATASET_DIR``; returns
    that folder. A bad map or option is a ValueError naming the option and its value."""
    from sng.world.generate import GenerateConfig, generate

    root = Path(out_dir) / MAP_DATASET_DIR
    try:
        cfg = GenerateConfig(scenes=scenes, seed=seed, scenes_per_map=scenes_per_map,
                             vehicles=vehicles, max_duration_s=duration_s, map_file=str(map_path),
                             workers=workers, min_route_m=min_route_m, max_route_m=max_route_m,
                             families=families)
    except ValueError as err:
        raise ValueError(f"openloop --map: {err}") from None
    try:
        generate(root, cfg, progress=progress)
    except ValueError as err:
        if str(err).startswith("--map"):   # the map itself named already (missing, empty folder)
            raise
        raise ValueError(f"--map {map_path}: {err}") from None
    return root


def splits_with_samples(root: Path) -> list[str]:
    """The splits of a dataset that hold samples, in SPLITS order (a dataset generated from a
    user map scores all of them: its scenes are all unseen)."""
    from sng.world.dataset import SPLITS, load_manifest

    shards = load_manifest(Path(root))["shards"]
    return [k for k in SPLITS if any(s["split"] == k and int(s["samples"]) for s in shards)]
