"""How an ego follows a plan for one step: the interface the closed loops move their ego
through, and the world's kinematic model. The scorer's C++ tracker behind the same interface is
``sng.eval.simulation.TrackerEgo``; ``sng.eval.simulation.ego_motion_model`` picks one by name.

    ego = KinematicEgo()
    ego.reset(speed_mps)
    moved = ego.step(pose, speed_mps, plan, dt_s)   # plan: (8, 3) ego frame at 0.5..4 s, or None
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from sng.sample import FUTURE_DT_S

MAX_ACCEL = 4.0        # [m/s^2] kinematic tracker limits
MAX_DECEL = 8.0        # [m/s^2]
MAX_CURVATURE = 0.2    # [1/m] (5 m turning radius)


@dataclass
class EgoMotionState:
    """The ego after one step of an ego motion model."""

    pose: np.ndarray       # (3,) world x, y, yaw of the rear axle
    speed_mps: float
    accel_mps2: float      # [m/s^2] longitudinal, over the step
    yaw_rate_rps: float    # [rad/s]


class EgoMotion(Protocol):
    """How the world's ego follows a plan for one step: ``reset`` at the route's start,
    ``step`` from (pose, speed) along an (8, 3) ego-frame plan, or None for an invalid plan (the
    ego brakes straight)."""

    def reset(self, speed_mps: float) -> None: ...

    def step(self, pose: np.ndarray, speed_mps: float, plan: np.ndarray | None,
             dt_s: float) -> EgoMotionState: ...


class KinematicEgo:
    """A unicycle on the rear axle: the speed and curvature that follow the plan's first pose,
    acceleration within [-MAX_DECEL, MAX_ACCEL], curvature within MAX_CURVATURE."""

    def reset(self, speed_mps: float) -> None:
        pass

    @staticmethod
    def track(plan: np.ndarray, v: float, dt_s: float) -> tuple[float, float]:
        """Speed and curvature that follow the trajectory over the next step (ego frame).

        Speed: the constant acceleration that takes the ego from its current speed to the
        trajectory's first pose (0.5 s) in 0.5 s, applied for one step. (Driving the step at the
        average speed up to that pose instead made the speed jump at each new plan: the
        expert's closed-loop lon. jerk left NAVSIM's bound in most 2 s segments. A cubic through
        the 0.5 and 1.0 s poses was tried too and was jerkier.) Curvature: the arc through the
        first pose (the step is short: less noise than the 0.1 s point).
        """
        ax_, ay_ = float(plan[0, 0]), float(plan[0, 1])
        d2 = ax_ * ax_ + ay_ * ay_
        kappa = 2.0 * ay_ / d2 if d2 > 1e-4 else 0.0
        if ax_ < 0:
            return 0.0, 0.0  # no reversing
        accel = 2.0 * (math.sqrt(d2) - v * FUTURE_DT_S) / (FUTURE_DT_S * FUTURE_DT_S)
        v_cmd = max(v + accel * dt_s, 0.0)
        return v_cmd, float(np.clip(kappa, -MAX_CURVATURE, MAX_CURVATURE))

    def step(self, pose: np.ndarray, speed_mps: float, plan: np.ndarray | None,
             dt_s: float) -> EgoMotionState:
        v0 = speed_mps
        if plan is None:
            v_cmd, kappa = max(v0 - MAX_DECEL * dt_s, 0.0), 0.0
        else:
            v_cmd, kappa = self.track(plan, v0, dt_s)
        a = float(np.clip((v_cmd - v0) / dt_s, -MAX_DECEL, MAX_ACCEL))
        v = max(v0 + a * dt_s, 0.0)
        v_mid = (v0 + v) / 2
        yaw_rate = v_mid * kappa
        yaw0 = float(pose[2])
        yaw_mid = yaw0 + yaw_rate * dt_s / 2
        x = float(pose[0]) + v_mid * math.cos(yaw_mid) * dt_s
        y = float(pose[1]) + v_mid * math.sin(yaw_mid) * dt_s
        yaw = math.atan2(math.sin(yaw0 + yaw_rate * dt_s), math.cos(yaw0 + yaw_rate * dt_s))
        return EgoMotionState(np.array([x, y, yaw]), v, (v - v0) / dt_s, yaw_rate)
