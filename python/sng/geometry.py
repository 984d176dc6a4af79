"""The project's geometry, one home for it: angles, the world <-> ego frame transforms, polyline
projection (C++, sng._pdm), resampling and a clamped spline. Pure functions, no I/O.

Frames (README "Conventions of the message contract"): world = x east, y north, yaw
counter-clockwise from +x; ego = the rear axle of the pose ``origin`` (world x, y, yaw), x forward,
y left. Every transform takes ``(values, origin)`` in that order. Savitzky-Golay filtering:
``sng.comfort``.
"""

from __future__ import annotations

import numpy as np

from sng import _pdm


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Wrap to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def _check_rows(values: np.ndarray, origin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    values = np.asarray(values, dtype=float)
    origin = np.asarray(origin, dtype=float)
    if values.ndim == 0 or values.shape[-1] not in (2, 3):
        raise ValueError(f"values must have shape (..., 2) points or (..., 3) poses, got "
                         f"{values.shape}")
    if origin.shape != (3,):
        raise ValueError(f"origin must be a (3,) pose x, y, yaw, got shape {origin.shape}")
    return values, origin


def ego_to_world(values: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(..., 2) points or (..., 3) poses (x, y[, yaw]) in the ego frame of ``origin`` (the world
    x, y, yaw of the ego) -> the world frame. Yaw is not wrapped."""
    values, origin = _check_rows(values, origin)
    c, s = np.cos(origin[2]), np.sin(origin[2])
    out = np.empty_like(values)
    out[..., 0] = origin[0] + c * values[..., 0] - s * values[..., 1]
    out[..., 1] = origin[1] + s * values[..., 0] + c * values[..., 1]
    if values.shape[-1] == 3:
        out[..., 2] = values[..., 2] + origin[2]
    return out


def world_to_ego(values: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(..., 2) points or (..., 3) poses in the world frame -> the ego frame of ``origin``;
    the inverse of ego_to_world, yaw wrapped to [-pi, pi)."""
    values, origin = _check_rows(values, origin)
    c, s = np.cos(origin[2]), np.sin(origin[2])
    dx = values[..., 0] - origin[0]
    dy = values[..., 1] - origin[1]
    out = np.empty_like(values)
    out[..., 0] = c * dx + s * dy
    out[..., 1] = -s * dx + c * dy
    if values.shape[-1] == 3:
        out[..., 2] = wrap_angle(values[..., 2] - origin[2])
    return out


def project_points(points: np.ndarray, polyline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest projection of points (N, 2) on a polyline (M, 2), M >= 2.

    Returns arc length s (N,) of the projection from the polyline start and the signed lateral
    offset (N,) (left of the driving direction positive). Long polylines (M > 64) are searched
    coarse to fine: the nearest of every 8th vertex, then the 48 segments around it exactly;
    exact unless another part of the polyline comes within reach of the point (loops).
    One implementation, in C++ (sng._pdm.ProjectPoints, cpp/pdm/polyline.h)."""
    polyline = np.asarray(polyline, dtype=float)
    if polyline.ndim != 2 or polyline.shape[0] < 2 or polyline.shape[1] != 2:
        raise ValueError(f"polyline must have shape (M >= 2, 2), got {polyline.shape}")
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    return _pdm.ProjectPoints(points, polyline)


def resample_polyline(polyline: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Points (len(s), 3) x, y, tangent yaw at arc lengths s (clamped to the ends)."""
    polyline = np.asarray(polyline, dtype=float)
    seg = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-9])
    polyline = polyline[keep]
    if len(polyline) < 2:
        raise ValueError("polyline must have at least 2 distinct points")
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(polyline, axis=0), axis=1))])
    s = np.clip(np.asarray(s, dtype=float), 0.0, cum[-1])
    x = np.interp(s, cum, polyline[:, 0])
    y = np.interp(s, cum, polyline[:, 1])
    seg_yaw = np.arctan2(np.diff(polyline[:, 1]), np.diff(polyline[:, 0]))
    k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg_yaw) - 1)
    return np.stack([x, y, seg_yaw[k]], axis=-1)


def clamped_spline(t_knots: np.ndarray, values: np.ndarray, start_slope: np.ndarray,
                   t_eval: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic spline through values (B, K) at t_knots (K,), first derivative start_slope (B,) at
    the first knot, constant second derivative over the last interval (no artificial
    deceleration at the horizon). Returns value, 1st and 2nd derivative
    (B, len(t_eval)) at t_eval."""
    t = np.asarray(t_knots, dtype=float)
    y = np.asarray(values, dtype=float)
    n = len(t)
    h = np.diff(t)
    # Unknowns: second derivatives M_0..M_{n-1}.
    a = np.zeros((n, n))
    rhs = np.zeros((y.shape[0], n))
    a[0, 0], a[0, 1] = 2 * h[0], h[0]
    rhs[:, 0] = 6 * ((y[:, 1] - y[:, 0]) / h[0] - start_slope)
    for i in range(1, n - 1):
        a[i, i - 1], a[i, i], a[i, i + 1] = h[i - 1], 2 * (h[i - 1] + h[i]), h[i]
        rhs[:, i] = 6 * ((y[:, i + 1] - y[:, i]) / h[i] - (y[:, i] - y[:, i - 1]) / h[i - 1])
    a[n - 1, n - 2], a[n - 1, n - 1] = -1.0, 1.0  # constant curvature in the last interval
    m = np.linalg.solve(a, rhs.T).T                                        # (B, n)
    k = np.clip(np.searchsorted(t, t_eval, side="right") - 1, 0, n - 2)
    hk = h[k]
    dl = t_eval - t[k]
    dr = t[k + 1] - t_eval
    m0, m1 = m[:, k], m[:, k + 1]
    y0, y1 = y[:, k], y[:, k + 1]
    val = (m0 * dr**3 + m1 * dl**3) / (6 * hk) + (y0 / hk - m0 * hk / 6) * dr \
        + (y1 / hk - m1 * hk / 6) * dl
    d1 = (-m0 * dr**2 + m1 * dl**2) / (2 * hk) - (y0 / hk - m0 * hk / 6) + (y1 / hk - m1 * hk / 6)
    d2 = (m0 * dr + m1 * dl) / hk
    return val, d1, d2
