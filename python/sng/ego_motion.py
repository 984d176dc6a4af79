"""How the ego follows a plan for one step: the interface the closed loops move their ego
through. Its implementation is the scorer's own C++ tracker, ``sng.eval.simulation.TrackerEgo``
(the default of the SUMO world, ``sng.world.closed_loop.ClosedLoopWorld``, and of the
evaluation's ``sng.eval.closed_loop.run_route``), so that the world's ego drives a plan as the
PDM score simulates it.

    ego = TrackerEgo()
    ego.reset(speed_mps)
    moved = ego.step(pose, speed_mps, plan, dt_s)   # plan: (8, 3) ego frame at 0.5..4 s, or None
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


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
