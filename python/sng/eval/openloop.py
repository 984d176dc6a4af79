"""Open-loop displacement errors of ego-frame plans against the expert future."""

from __future__ import annotations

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
