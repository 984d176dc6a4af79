"""Checks on the expert's driving: comfort bounds (ANCHORS.md section 5), collisions, off-road.

Used by the tests and by ``python/benchmarks/world_expert.py``. Comfort is evaluated as NAVSIM
does on filtered states: a Savitzky-Golay filter (window 15 at 10 Hz, order 2) on the signals,
derivatives by the filter too.
"""

from __future__ import annotations

import math

import numpy as np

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


def savgol(y: np.ndarray, dt: float, deriv: int = 0, window: int = 15, order: int = 2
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


def box_polygon(x: float, y: float, yaw: float, length: float, width: float):
    from shapely.geometry import Polygon

    c, s = math.cos(yaw), math.sin(yaw)
    pts = [(x + c * dx - s * dy, y + s * dx + c * dy)
           for dx, dy in ((length / 2, width / 2), (length / 2, -width / 2),
                          (-length / 2, -width / 2), (-length / 2, width / 2))]
    return Polygon(pts)


def ego_box(pose: np.ndarray, length: float = 4.6, width: float = 1.85,
            rear_overhang: float = 0.9) -> tuple[float, float, float, float, float]:
    """(x, y, yaw, length, width) of the ego box centre from the rear-axle pose."""
    off = length / 2 - rear_overhang
    return (float(pose[0] + off * math.cos(pose[2])), float(pose[1] + off * math.sin(pose[2])),
            float(pose[2]), length, width)


def ego_collides(pose: np.ndarray, objects: np.ndarray) -> list[int]:
    """Ids of objects whose box overlaps the ego box (objects: sample.OBJ_* rows)."""
    if len(objects) == 0:
        return []
    e = box_polygon(*ego_box(pose))
    return [int(o[9]) for o in objects
            if np.hypot(o[0] - pose[0], o[1] - pose[1]) < 15.0
            and e.intersects(box_polygon(o[0], o[1], o[2], o[3], o[4]))]


def ego_off_road(pose: np.ndarray, drivable, tolerance_m: float = 0.1) -> bool:
    """True if a corner of the ego box lies outside the drivable area (shapely geometry)."""
    from shapely.geometry import Point

    poly = box_polygon(*ego_box(pose))
    area = drivable.buffer(tolerance_m)
    return not all(area.contains(Point(p)) for p in list(poly.exterior.coords)[:4])
