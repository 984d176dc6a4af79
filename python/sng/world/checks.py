"""Checks on the expert's driving: comfort bounds (ANCHORS.md section 5), collisions, off-road.

Used by the tests and by ``python/benchmarks/world_expert.py``. Comfort is evaluated on filtered
states as NAVSIM does, with a Savitzky-Golay filter (order 2, derivatives by the filter too), but
with a shorter window (0.7 s: 7 states at 10 Hz) than the 1.5 s one commonly used, so the check is
stricter than the benchmark's.
"""

from __future__ import annotations

import math

import numpy as np

from sng.vehicle import EGO

# ANCHORS.md section 5 comfort bounds
LON_ACCEL_MIN, LON_ACCEL_MAX = -4.05, 2.40   # [m/s^2]
LAT_ACCEL_MAX = 4.89                         # [m/s^2]
JERK_MAX = 8.37                              # [m/s^3]
LON_JERK_MAX = 4.13                          # [m/s^3]
YAW_RATE_MAX = 0.95                          # [rad/s]
YAW_ACCEL_MAX = 1.93                         # [rad/s^2]


def _savgol_coeffs(window: int, order: int, deriv: int, dt: float) -> np.ndarray:
    half = window // 2
    x = np.arange(-half, half + 1, dtype=np.float64)
    a = np.vander(x, order + 1, increasing=True)        # (window, order+1)
    pinv = np.linalg.pinv(a)                            # (order+1, window)
    return pinv[deriv] * math.factorial(deriv) / dt ** deriv


FILTER_WINDOW = 7  # [states] Savitzky-Golay window at 10 Hz


def savgol(y: np.ndarray, dt: float, deriv: int = 0, window: int = FILTER_WINDOW, order: int = 2
           ) -> np.ndarray:
    """Savitzky-Golay smoothing / derivative of a 1-D signal (edges padded by reflection)."""
    y = np.asarray(y, dtype=np.float64)
    if y.ndim != 1:
        raise ValueError(f"savgol: expected a 1-D signal, got shape {y.shape}")
    if len(y) == 0:
        return y.copy()
    window = min(window, len(y) if len(y) % 2 else len(y) - 1)
    if window <= order:
        return np.gradient(y, dt) if deriv == 1 and len(y) > 1 else (
            y.copy() if deriv == 0 else np.zeros_like(y))
    c = _savgol_coeffs(window, order, deriv, dt)
    half = window // 2
    pad = np.concatenate([2 * y[0] - y[half:0:-1], y, 2 * y[-1] - y[-2:-half - 2:-1]])
    return np.convolve(pad, c[::-1], mode="valid")


def comfort_metrics(log: np.ndarray, dt: float = 0.1) -> dict[str, np.ndarray]:
    """Filtered lon/lat accel, jerk, lon jerk, yaw rate, yaw accel of an ego log window.

    ``log`` columns as ``scene.simulate``: t, x, y, yaw, vx, vy, ax, ay, yaw_rate, s.
    """
    log = np.asarray(log, dtype=np.float64)
    if log.ndim != 2 or log.shape[1] < 9:
        raise ValueError(f"comfort_metrics: expected (N, >=9) ego log, got {log.shape}")
    if not np.all(np.isfinite(log[:, :9])):
        raise ValueError("comfort_metrics: ego log contains NaN or inf")
    ax = savgol(log[:, 6], dt)
    ay = savgol(log[:, 7], dt)
    yaw_rate = savgol(log[:, 8], dt)
    return {"lon_accel": ax, "lat_accel": ay,
            "jerk": savgol(np.hypot(log[:, 6], log[:, 7]), dt, deriv=1),
            "lon_jerk": savgol(log[:, 6], dt, deriv=1), "yaw_rate": yaw_rate,
            "yaw_accel": savgol(log[:, 8], dt, deriv=1)}


def comfort_ok(log: np.ndarray, dt: float = 0.1) -> bool:
    m = comfort_metrics(log, dt)
    return bool(np.all((m["lon_accel"] > LON_ACCEL_MIN) & (m["lon_accel"] < LON_ACCEL_MAX))
                and np.all(np.abs(m["lat_accel"]) < LAT_ACCEL_MAX)
                and np.all(np.abs(m["jerk"]) < JERK_MAX)
                and np.all(np.abs(m["lon_jerk"]) < LON_JERK_MAX)
                and np.all(np.abs(m["yaw_rate"]) < YAW_RATE_MAX)
                and np.all(np.abs(m["yaw_accel"]) < YAW_ACCEL_MAX))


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
    from sng import collision

    near = objects[np.hypot(objects[:, 0] - pose[0], objects[:, 1] - pose[1]) < 15.0]
    if len(near) == 0:
        return []
    ego = np.asarray(ego_box(pose), dtype=np.float64)[None, :]
    hits = collision.CollisionMatrix(ego, near[:, None, :5].copy())  # (1, O)
    return [int(near[i, 9]) for i in np.nonzero(np.asarray(hits)[0])[0]]


def ego_off_road(pose: np.ndarray, parts: list[np.ndarray]) -> bool:
    """True if a corner of the ego box lies outside the union of drivable ``parts``."""
    from sng import collision

    area = collision.DrivableArea(parts)
    return not area.ContainsBox(collision.Box2(*ego_box(pose)))
