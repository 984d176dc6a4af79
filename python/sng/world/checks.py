"""Checks on the expert's driving: comfort, collisions, off-road.

Used by the tests and by ``python/benchmarks/world_expert.py``. Comfort: NAVSIM's bounds on the
expert's logged accelerations and yaw rate filtered by the project's one Savitzky-Golay filter
(``sng.comfort.logged_signals``, order 2, derivatives by the filter too) over a 0.7 s window
(7 states at 10 Hz), shorter, so stricter, than the PDM score's (``sng.comfort.navsim_signals``).
"""

from __future__ import annotations

import math

import numpy as np

from sng import collision
from sng.comfort import ComfortBounds, logged_signals, within_bounds
from sng.vehicle import EGO
from sng.world.ego_log import EgoLog

FILTER_WINDOW = 7  # [states] Savitzky-Golay window at 10 Hz
BOUNDS = ComfortBounds()


def comfort_metrics(log: EgoLog, dt: float = 0.1) -> dict[str, np.ndarray]:
    """Filtered lon/lat accel, jerk, lon jerk, yaw rate, yaw accel of an ego log (window)."""
    if not isinstance(log, EgoLog):
        raise TypeError(f"comfort_metrics: expected an EgoLog, got {type(log).__name__}")
    for name in ("t", "pose", "velocity", "accel", "yaw_rate"):
        if not np.all(np.isfinite(getattr(log, name))):
            raise ValueError(f"comfort_metrics: EgoLog.{name} contains NaN or inf")
    return logged_signals(log.accel[:, 0], log.accel[:, 1], log.yaw_rate, dt, FILTER_WINDOW)


def comfort_ok(log: EgoLog, dt: float = 0.1) -> bool:
    """The log's filtered signals stay within NAVSIM's comfort bounds (sng.comfort)."""
    m = {k: v[None] for k, v in comfort_metrics(log, dt).items()}
    return bool(within_bounds(m, BOUNDS)[0])


def comfort_windows(log: EgoLog, window: int, stride: int, dt: float = 0.1) -> np.ndarray:
    """(W,) bool: whether each ``window``-state slice of the log, every ``stride`` states, stays
    within the bounds. The signals are filtered once over the whole log, so a slice's verdict
    does not depend on where it starts (the filter's fitted edges lie at the log's ends only)."""
    if window < 1 or stride < 1:
        raise ValueError(f"comfort_windows: window and stride must be >= 1, got {window}, "
                         f"{stride}")
    m = comfort_metrics(log, dt)
    starts = range(0, len(log) - window + 1, stride)
    if not len(starts):
        return np.zeros(0, dtype=bool)
    rows = {k: np.stack([v[i:i + window] for i in starts]) for k, v in m.items()}
    return within_bounds(rows, BOUNDS).astype(bool)


def ego_box(pose: np.ndarray, length: float = EGO.length_m, width: float = EGO.width_m,
            rear_overhang: float = EGO.rear_overhang_m
            ) -> tuple[float, float, float, float, float]:
    """(x, y, yaw, length, width) of the ego box centre from the rear-axle pose."""
    off = length / 2 - rear_overhang
    return (float(pose[0] + off * math.cos(pose[2])), float(pose[1] + off * math.sin(pose[2])),
            float(pose[2]), length, width)


def ego_collides(pose: np.ndarray, objects: np.ndarray) -> list[int]:
    """Ids of objects whose box overlaps the ego box (objects: sample.OBJ_* rows).

    Uses the project's one collision implementation (``sng.collision``, FCL in C++).
    """
    if len(objects) == 0:
        return []
    near = objects[np.hypot(objects[:, 0] - pose[0], objects[:, 1] - pose[1]) < 15.0]
    if len(near) == 0:
        return []
    ego = np.asarray(ego_box(pose), dtype=np.float64)[None, :]
    hits = collision.CollisionMatrix(ego, near[:, None, :5].copy())  # (1, O)
    return [int(near[i, 9]) for i in np.nonzero(np.asarray(hits)[0])[0]]


def ego_off_road(pose: np.ndarray, parts: list[np.ndarray]) -> bool:
    """True if a corner of the ego box lies outside the union of drivable ``parts``."""
    area = collision.DrivableArea(parts)
    return not area.ContainsBox(collision.Box2(*ego_box(pose)))
