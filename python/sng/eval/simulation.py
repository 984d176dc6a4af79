"""Plan -> simulated ego motion: a smooth 10 Hz reference from the 8 plan poses, tracked on a
kinematic bicycle model by an LQR lateral controller and a feed-forward + P longitudinal one.
Batched over B plans; everything in the ego frame at plan time."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sng.eval.config import EgoGeometry, TrackerConfig
from sng.eval.geometry import clamped_spline, wrap_angle
from sng.sample import FUTURE_DT_S, FUTURE_POSES

_GAIN_SPEEDS = np.linspace(0.0, 40.0, 81)  # [m/s] speeds of the LQR gain table


@dataclass
class Reference:
    """Time-indexed reference (B, T + 1) for t = 0, dt, ..., horizon."""

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray
    accel: np.ndarray
    curvature: np.ndarray


@dataclass
class SimulatedStates:
    """Simulated ego (B, T + 1): rear-axle pose in the ego frame at plan time, speed, controls."""

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray
    accel: np.ndarray
    steer: np.ndarray

    def poses(self) -> np.ndarray:
        return np.stack([self.x, self.y, self.yaw], axis=-1)


def check_plans(plans: np.ndarray) -> np.ndarray:
    plans = np.asarray(plans, dtype=float)
    if plans.ndim == 2:
        plans = plans[None]
    if plans.ndim != 3 or plans.shape[1:] != (FUTURE_POSES, 3):
        raise ValueError(f"plans must have shape (B, {FUTURE_POSES}, 3) or ({FUTURE_POSES}, 3), "
                         f"got {np.shape(plans)}")
    bad = ~np.isfinite(plans)
    if bad.any():
        b, t, c = np.argwhere(bad)[0]
        raise ValueError(f"plans[{b}, {t}, {c}] must be finite, got {plans[b, t, c]}")
    return plans


def reference_from_plans(plans: np.ndarray, speed_mps: np.ndarray | float, dt_s: float,
                         num_steps: int) -> Reference:
    """Spline through (0, 0, 0) and the 8 poses, leaving the origin at the ego's current speed
    (a scalar or one per plan)."""
    plans = check_plans(plans)
    b = plans.shape[0]
    speed_mps = np.broadcast_to(np.asarray(speed_mps, dtype=float), (b,))
    t_knots = FUTURE_DT_S * np.arange(FUTURE_POSES + 1)
    t_eval = dt_s * np.arange(num_steps + 1)
    xs = np.concatenate([np.zeros((b, 1)), plans[..., 0]], 1)
    ys = np.concatenate([np.zeros((b, 1)), plans[..., 1]], 1)
    x, vx, ax = clamped_spline(t_knots, xs, speed_mps, t_eval)
    y, vy, ay = clamped_spline(t_knots, ys, np.zeros(b), t_eval)
    speed = np.hypot(vx, vy)
    # Heading: the plan's yaw, interpolated (unwrapped) so that a plan that stands still keeps it.
    yaw_knots = np.unwrap(np.concatenate([np.zeros((b, 1)), plans[..., 2]], 1), axis=1)
    yaw = np.stack([np.interp(t_eval, t_knots, yk) for yk in yaw_knots]) if b else x.copy()
    moving = speed > 0.1
    path_yaw = np.arctan2(vy, vx)
    yaw = np.where(moving, yaw + wrap_angle(path_yaw - yaw), yaw)
    accel = np.where(moving, (vx * ax + vy * ay) / np.maximum(speed, 1e-6), 0.0)
    curvature = np.where(moving, (vx * ay - vy * ax) / np.maximum(speed, 1e-6) ** 3, 0.0)
    return Reference(x, y, yaw, speed, accel, curvature)


@lru_cache(maxsize=8)
def lqr_gains(tracker: TrackerConfig, wheel_base_m: float) -> np.ndarray:
    """(len(_GAIN_SPEEDS), 2) steady-state LQR gains on (lateral error, heading error) of the
    discrete kinematic error model, one per speed (speeds below 1 m/s use the 1 m/s gain)."""
    q = np.diag([tracker.lat_q_offset, tracker.lat_q_heading])
    r = np.array([[tracker.lat_r_steer]])
    gains = np.zeros((len(_GAIN_SPEEDS), 2))
    dt = tracker.dt_s
    for i, v in enumerate(np.maximum(_GAIN_SPEEDS, 1.0)):
        a = np.array([[1.0, v * dt], [0.0, 1.0]])
        bm = np.array([[0.0], [v * dt / wheel_base_m]])
        p = q.copy()
        for _ in range(500):  # Riccati iteration to the steady state
            k = np.linalg.solve(r + bm.T @ p @ bm, bm.T @ p @ a)
            p_next = q + a.T @ p @ (a - bm @ k)
            if np.max(np.abs(p_next - p)) < 1e-10:
                p = p_next
                break
            p = p_next
        gains[i] = np.linalg.solve(r + bm.T @ p @ bm, bm.T @ p @ a)[0]
    return gains


def simulate(reference: Reference, speed_mps: np.ndarray | float, tracker: TrackerConfig,
             ego: EgoGeometry) -> SimulatedStates:
    """Track each reference from its ego's current state (origin, heading 0, speed_mps (B,))."""
    b, n = reference.x.shape
    dt = tracker.dt_s
    gains = lqr_gains(tracker, ego.wheel_base_m)
    v_step = float(_GAIN_SPEEDS[1] - _GAIN_SPEEDS[0])
    last = len(_GAIN_SPEEDS) - 1
    wb = ego.wheel_base_m
    lon_gain = tracker.lon_gain_per_s
    lon_pos_gain = lon_gain**2 / 4.0  # critically damped position loop with lon_gain_per_s
    # Step-major copies so that each step reads contiguous rows.
    rx, ry, ryaw = reference.x.T.copy(), reference.y.T.copy(), reference.yaw.T.copy()
    rv, ra = reference.speed.T.copy(), reference.accel.T.copy()
    steer_ff = np.arctan(wb * reference.curvature.T)
    cos_r, sin_r = np.cos(ryaw), np.sin(ryaw)
    out = np.zeros((6, n, b))  # x, y, yaw, v, accel, steer
    x, y, yaw, v, acc, steer = out
    v[0] = speed_mps
    for k in range(n - 1):
        # Errors against the reference at the same time.
        ex, ey = x[k] - rx[k], y[k] - ry[k]
        e_lon = cos_r[k] * ex + sin_r[k] * ey
        e_lat = cos_r[k] * ey - sin_r[k] * ex
        e_yaw = (yaw[k] - ryaw[k] + np.pi) % (2 * np.pi) - np.pi
        f = np.minimum(v[k] / v_step, last - 1e-9)
        j = f.astype(int)
        w = f - j
        g = gains[j] * (1 - w)[:, None] + gains[j + 1] * w[:, None]        # (B, 2)
        delta = steer_ff[k] - (g[:, 0] * e_lat + g[:, 1] * e_yaw)
        delta = np.minimum(np.maximum(delta, -tracker.max_steer_rad), tracker.max_steer_rad)
        a = ra[k] + lon_gain * (rv[k] - v[k]) - lon_pos_gain * e_lon
        # No reversing: the plan's poses are forward motion; a braking car stops at 0.
        a = np.maximum(np.minimum(a, tracker.max_accel_mps2),
                       np.maximum(tracker.min_accel_mps2, -v[k] / dt))
        acc[k], steer[k] = a, delta
        x[k + 1] = x[k] + v[k] * np.cos(yaw[k]) * dt
        y[k + 1] = y[k] + v[k] * np.sin(yaw[k]) * dt
        yaw[k + 1] = yaw[k] + v[k] / wb * np.tan(delta) * dt
        v[k + 1] = v[k] + a * dt
    if n > 1:
        acc[-1], steer[-1] = acc[-2], steer[-2]
    return SimulatedStates(*(np.ascontiguousarray(a.T) for a in out))


def simulate_plans(plans: np.ndarray, speed_mps: np.ndarray | float, tracker: TrackerConfig,
                   ego: EgoGeometry, num_steps: int) -> SimulatedStates:
    """Spline each plan to a 10 Hz reference and track it (see simulate)."""
    ref = reference_from_plans(plans, speed_mps, tracker.dt_s, num_steps)
    return simulate(ref, speed_mps, tracker, ego)


def center_boxes(poses: np.ndarray, ego: EgoGeometry) -> np.ndarray:
    """(..., 3) rear-axle poses -> (..., 5) ego boxes (centre x, y, yaw, length, width)."""
    out = np.empty(poses.shape[:-1] + (5,))
    out[..., 0] = poses[..., 0] + ego.rear_axle_to_center_m * np.cos(poses[..., 2])
    out[..., 1] = poses[..., 1] + ego.rear_axle_to_center_m * np.sin(poses[..., 2])
    out[..., 2] = poses[..., 2]
    out[..., 3] = ego.length_m
    out[..., 4] = ego.width_m
    return out
