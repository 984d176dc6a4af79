"""The planner interface used by open-loop and closed-loop evaluation, and the baselines.

    class Planner(Protocol):
        name: str
        def plan(self, observation: Observation) -> np.ndarray   # (8, 3) ego frame, 0.5..4 s

An Observation is what a planner may look at: the ego state, route and maneuvers, map (lanes,
drivable area), current object boxes, the raw Sample when one exists (camera, history). The
expert future is privileged: it is filled only for oracles (`ExpertReplay.privileged = True`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol, runtime_checkable

import numpy as np

from sng.eval.reference import ReferencePlanner
from sng.eval.scene import Scene
from sng.sample import FUTURE_DT_S, FUTURE_POSES, Sample


@dataclass
class Observation:
    scene: Scene                  # objects_future removed (planners forecast for themselves)
    sample: Sample | None = None  # raw sample (camera, history) when the scene came from one
    expert: np.ndarray | None = None  # (8, 3) [GT]; only for planners with privileged = True
    raw: object | None = None     # the closed-loop world's own observation, when there is one

    @classmethod
    def from_scene(cls, scene: Scene, sample: Sample | None = None,
                   privileged: bool = False, raw: object | None = None) -> Observation:
        public = replace(scene, objects_future=None, expert=None)
        return cls(public, sample, scene.expert if privileged else None, raw)


@runtime_checkable
class Planner(Protocol):
    name: str

    def plan(self, observation: Observation) -> np.ndarray:
        """(8, 3) ego-frame x, y, yaw at t = 0.5..4 s."""
        ...


def check_plan(plan: np.ndarray, planner: str) -> np.ndarray:
    plan = np.asarray(plan, dtype=float)
    if plan.shape != (FUTURE_POSES, 3):
        raise ValueError(f"planner {planner}: plan must have shape ({FUTURE_POSES}, 3), "
                         f"got {plan.shape}")
    if not np.all(np.isfinite(plan)):
        raise ValueError(f"planner {planner}: plan contains NaN or inf")
    return plan


class ExpertReplay:
    """Upper bound: replays the expert's future (privileged)."""

    name = "expert_replay"
    privileged = True

    def plan(self, observation: Observation) -> np.ndarray:
        if observation.expert is None:
            raise ValueError("expert_replay needs Observation.expert (privileged observation)")
        return observation.expert


class ConstantVelocity:
    """Keeps the current speed and heading for 4 s."""

    name = "constant_velocity"
    privileged = False

    def plan(self, observation: Observation) -> np.ndarray:
        v = observation.scene.speed_mps
        t = FUTURE_DT_S * np.arange(1, FUTURE_POSES + 1)
        return np.stack([v * t, np.zeros_like(t), np.zeros_like(t)], -1)


class PdmClosedPlanner:
    """PDM-Closed-style planner (sng.eval.reference) on the public observation: objects are
    forecast at constant velocity, not taken from the log."""

    name = "pdm_closed"
    privileged = False

    def __init__(self, reference: ReferencePlanner | None = None) -> None:
        self.reference = reference or ReferencePlanner()

    def plan(self, observation: Observation) -> np.ndarray:
        scene = replace(observation.scene, scene_id=observation.scene.scene_id + "#pdm_closed")
        ref = self.reference.plan(scene)
        return ref.plan
