"""Plan -> simulated ego motion: a smooth 10 Hz reference from the 8 plan poses, tracked on a
kinematic bicycle model by an LQR lateral controller and a feed-forward + P longitudinal one,
whose commands reach the car through nuPlan's first-order actuator lag (acceleration 0.2 s,
steering 0.05 s), starting from the ego's current acceleration and steering angle. Batched over
B plans; everything in the ego frame at plan time. The tracking runs in C++ (cpp/pdm/, module
sng._pdm); the reference spline here in numpy. ``TrackerEgo`` steps an ego with the same tracker:
it moves the ego of every closed loop in the SUMO world (sng.world.closed_loop)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sng import _pdm
from sng.ego_motion import EgoMotionState
from sng.eval.config import PdmConfig, TrackerConfig
from sng.geometry import clamped_spline, ego_to_world, wrap_angle
from sng.sample import FUTURE_DT_S, FUTURE_POSES
from sng.vehicle import Vehicle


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
    # The spline moves backwards where it overshoots poses that stop (an all-zero plan from
    # speed: out to ~1.2 m and back): a car does not reverse, so there the reference keeps the
    # plan's heading and stands (speed 0), and the car brakes straight onto it, as NAVSIM's
    # tracker brakes on such a plan, instead of turning round to follow the spline back.
    backwards = (vx * np.cos(yaw) + vy * np.sin(yaw)) < 0.0
    speed = np.where(backwards, 0.0, speed)
    moving = speed > 0.1
    path_yaw = np.arctan2(vy, vx)
    yaw = np.where(moving, yaw + wrap_angle(path_yaw - yaw), yaw)
    accel = np.where(moving, (vx * ax + vy * ay) / np.maximum(speed, 1e-6), 0.0)
    curvature = np.where(moving, (vx * ay - vy * ax) / np.maximum(speed, 1e-6) ** 3, 0.0)
    return Reference(x, y, yaw, speed, accel, curvature)


@lru_cache(maxsize=8)
def tracker(config: TrackerConfig, ego: Vehicle) -> _pdm.Tracker:
    """The C++ tracker of a configuration and a car (its LQR gain table computed once):
    sng._pdm."""
    return _pdm.Tracker(_pdm.TrackerParams(
        dt_s=config.dt_s, lat_q_offset=config.lat_q_offset, lat_q_heading=config.lat_q_heading,
        lat_r_steer=config.lat_r_steer, lon_gain_per_s=config.lon_gain_per_s,
        max_steer_rad=ego.max_steer_rad, max_accel_mps2=ego.max_accel_mps2,
        min_accel_mps2=ego.min_accel_mps2, wheel_base_m=ego.wheel_base_m,
        accel_time_constant_s=config.accel_time_constant_s,
        steering_time_constant_s=config.steering_time_constant_s,
        feedforward_preview_steps=config.feedforward_preview_steps))


def initial_actuators(ego_state: np.ndarray, ego: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """The tracker's initial (acceleration [m/s^2], steering angle [rad]) of egos whose state is
    ego_state (B, 4) or (4,): vx, vy, ax, ay in the ego frame. Acceleration = ax; steering = the
    kinematic bicycle's angle for the measured lateral acceleration, atan(L ay / vx^2), when
    vx > 1 m/s (below, ay says little about the curvature) else 0, clipped to the steering
    limit. Returns two (B,) arrays (B = 1 for a single state)."""
    st = np.asarray(ego_state, dtype=float).reshape(-1, 4)
    if not np.isfinite(st).all():
        b, c = np.argwhere(~np.isfinite(st))[0]
        raise ValueError(f"ego_state[{b}, {c}] must be finite, got {st[b, c]}")
    vx, ax, ay = st[:, 0], st[:, 2], st[:, 3]
    moving = vx > 1.0
    steer = np.where(moving, np.arctan(ego.wheel_base_m * ay / np.where(moving, vx, 1.0) ** 2),
                     0.0)
    limit = ego.max_steer_rad
    return ax.copy(), np.clip(steer, -limit, limit)


def simulate(reference: Reference, speed_mps: np.ndarray | float, tracker_config: TrackerConfig,
             ego: Vehicle, accel_mps2: np.ndarray | float = 0.0,
             steer_rad: np.ndarray | float = 0.0) -> SimulatedStates:
    """Track each reference from its ego's current state: origin, heading 0, speed_mps, and the
    actuators at accel_mps2 / steer_rad (each a scalar or (B,); see initial_actuators).

    Kinematic bicycle at tracker_config.dt_s; lateral: LQR on (lateral, heading) error with a
    gain table over speed plus curvature feed-forward; longitudinal: reference acceleration +
    speed and position feedback, no reversing; both commands low-pass filtered (nuPlan's
    actuator lag, tracker_config.*_time_constant_s). One implementation, in C++ (cpp/pdm/)."""
    b = reference.x.shape[0]

    def per_plan(value: np.ndarray | float, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != b):
            raise ValueError(f"{name} must be a scalar or have shape ({b},), got {arr.shape}")
        return np.ascontiguousarray(np.broadcast_to(arr, (b,)))

    out = tracker(tracker_config, ego).Simulate(
        reference.x, reference.y, reference.yaw, reference.speed, reference.accel,
        reference.curvature, per_plan(speed_mps, "speed_mps"),
        per_plan(accel_mps2, "accel_mps2"), per_plan(steer_rad, "steer_rad"))
    return SimulatedStates(out["x"], out["y"], out["yaw"], out["speed"], out["accel"],
                           out["steer"])


def simulate_plans(plans: np.ndarray, speed_mps: np.ndarray | float,
                   tracker_config: TrackerConfig, ego: Vehicle, num_steps: int,
                   accel_mps2: np.ndarray | float = 0.0,
                   steer_rad: np.ndarray | float = 0.0) -> SimulatedStates:
    """Spline each plan to a 10 Hz reference and track it (see simulate)."""
    ref = reference_from_plans(plans, speed_mps, tracker_config.dt_s, num_steps)
    return simulate(ref, speed_mps, tracker_config, ego, accel_mps2, steer_rad)


def center_boxes(poses: np.ndarray, ego: Vehicle) -> np.ndarray:
    """(..., 3) rear-axle poses -> (..., 5) ego boxes (centre x, y, yaw, length, width)."""
    out = np.empty(poses.shape[:-1] + (5,))
    out[..., 0] = poses[..., 0] + ego.rear_axle_to_center_m * np.cos(poses[..., 2])
    out[..., 1] = poses[..., 1] + ego.rear_axle_to_center_m * np.sin(poses[..., 2])
    out[..., 2] = poses[..., 2]
    out[..., 3] = ego.length_m
    out[..., 4] = ego.width_m
    return out


class TrackerEgo:
    """An ego motion model (sng.ego_motion.EgoMotion) that is the scorer's own tracker
    (simulate_plans: the plan splined to a 10 Hz reference, LQR lateral and feed-forward + P
    longitudinal control of a kinematic bicycle behind nuPlan's actuator lag), one step at a time:
    the ego drives a plan as the PDM score simulates it. The actuators (applied acceleration,
    steering angle) carry over from step to step; an invalid plan is replaced by standing still (the
    tracker brakes straight onto the current pose, within the car's deceleration limit)."""

    def __init__(self, config: PdmConfig | None = None) -> None:
        self.config = config or PdmConfig()
        self.accel_mps2 = 0.0
        self.steer_rad = 0.0

    def reset(self, speed_mps: float) -> None:
        self.accel_mps2, self.steer_rad = 0.0, 0.0

    def step(self, pose: np.ndarray, speed_mps: float, plan: np.ndarray | None,
             dt_s: float) -> EgoMotionState:
        cfg = self.config
        if abs(dt_s - cfg.tracker.dt_s) > 1e-9:
            raise ValueError(f"TrackerEgo: the world's step {dt_s} s must be the tracker's "
                             f"dt_s {cfg.tracker.dt_s} s")
        plan = np.zeros((FUTURE_POSES, 3)) if plan is None else plan
        st = simulate_plans(plan, speed_mps, cfg.tracker, cfg.ego, cfg.num_steps,
                            self.accel_mps2, self.steer_rad)
        local = np.array([st.x[0, 1], st.y[0, 1], st.yaw[0, 1]])
        v = float(st.speed[0, 1])
        self.accel_mps2, self.steer_rad = float(st.accel[0, 1]), float(st.steer[0, 1])
        world = ego_to_world(local[None], np.asarray(pose, float))[0]
        world[2] = wrap_angle(world[2])
        return EgoMotionState(world, v, (v - speed_mps) / dt_s,
                              float(wrap_angle(local[2])) / dt_s)

