"""The ego's log of one simulated scene: a typed record, one row per 0.1 s step.

``scene.simulate`` writes it; samples, recovery paths, the expert checks and the preview read its
named fields (they read columns of a raw (N, 10) array before).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EgoLog:
    """States of the expert's ego, N steps (rows) at the simulation step. Arrays are float64
    but ``emergency``; ``log[k]``, ``log[a:b]`` and ``log[[i, j]]`` are EgoLogs of those rows."""

    t: np.ndarray          # (N,) [s] simulation time
    pose: np.ndarray       # (N, 3) world x [m], y [m], yaw [rad] (ccw from +x) of the rear axle
    velocity: np.ndarray   # (N, 2) ego-frame vx (forward), vy (left) [m/s]
    accel: np.ndarray      # (N, 2) ego-frame ax, ay [m/s^2]
    yaw_rate: np.ndarray   # (N,) [rad/s], ccw > 0
    s: np.ndarray          # (N,) [m] rear-axle arc length on the scene's route
    emergency: np.ndarray  # (N,) bool: the expert braked beyond its normal limits at this step

    def __post_init__(self) -> None:
        n = len(self.t)
        shapes = {"t": (n,), "pose": (n, 3), "velocity": (n, 2), "accel": (n, 2),
                  "yaw_rate": (n,), "s": (n,), "emergency": (n,)}
        for name, shape in shapes.items():
            got = np.shape(getattr(self, name))
            if got != shape:
                raise ValueError(f"EgoLog.{name}: expected shape {shape}, got {got}")

    @classmethod
    def from_steps(cls, rows: Sequence[Sequence[float]], emergency: Sequence[bool]) -> EgoLog:
        """From per-step rows (t, x, y, yaw, vx, vy, ax, ay, yaw_rate, s) and emergency flags."""
        a = np.asarray(rows, dtype=np.float64).reshape(-1, 10)
        return cls(t=a[:, 0], pose=a[:, 1:4], velocity=a[:, 4:6], accel=a[:, 6:8],
                   yaw_rate=a[:, 8], s=a[:, 9], emergency=np.asarray(emergency, dtype=bool))

    def __len__(self) -> int:
        return len(self.t)

    def __getitem__(self, rows) -> EgoLog:
        if isinstance(rows, (int, np.integer)):
            rows = [int(rows)]
        return EgoLog(self.t[rows], self.pose[rows], self.velocity[rows], self.accel[rows],
                      self.yaw_rate[rows], self.s[rows], self.emergency[rows])

    @property
    def speed(self) -> np.ndarray:
        """(N,) [m/s] forward speed vx (the expert never reverses)."""
        return self.velocity[:, 0]

    @property
    def motion(self) -> np.ndarray:
        """(N, 4) vx, vy, ax, ay: a sample's ``ego_state`` (and history) columns."""
        return np.concatenate([self.velocity, self.accel], axis=1)
