"""The planner interface used by open-loop and closed-loop evaluation, and the baselines.

    class Planner(Protocol):
        name: str
        def plan(self, observation: Observation) -> np.ndarray   # (8, 3) ego frame, 0.5..4 s

An Observation is everything a planner may look at, the same type in open loop (a dataset
sample), in the SUMO closed loop (``sng.eval.closed_loop``) and in the runtime's kinematic loop
(``sng.runtime.closed_loop``): the scene (ego pose and state, route and maneuvers, objects, map:
lanes, drivable area, traffic lights, lane speed limit), the camera images and the time. The
expert future is privileged: it is filled only for oracles (``ExpertReplay.privileged = True``);
a planner that needs the world itself (the closed loop's expert) is bound to it by the runner
(``bind_world``), it never reads the world through the observation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Protocol, runtime_checkable

import numpy as np

from sng.eval.reference import ReferencePlanner
from sng.eval.scene import Scene
from sng.sample import FUTURE_DT_S, FUTURE_POSES, Sample

#: camera names of Observation.images (as sng.world.camera and the image_t channels name them)
CAMERAS = ("front", "front_narrow", "rear")


@dataclass
class Observation:
    scene: Scene                  # objects_future and expert removed (planners forecast)
    # camera name (CAMERAS) -> its picture: uint8 RGB (H, W, 3) as the closed-loop world renders
    # it, or JPEG bytes as a dataset sample stores it; a camera that was not rendered is absent
    images: dict[str, np.ndarray | bytes] = field(default_factory=dict)
    # [s] simulated time of a closed-loop step (the clock a stateful planner runs on); None for
    # a dataset sample in open loop
    t_s: float | None = None
    expert: np.ndarray | None = None  # (8, 3) [GT]; only for planners with privileged = True

    def __post_init__(self) -> None:
        unknown = sorted(set(self.images) - set(CAMERAS))
        if unknown:
            raise ValueError(f"Observation.images: unknown camera(s) {unknown}; known: "
                             f"{list(CAMERAS)}")
        if self.t_s is not None and not math.isfinite(self.t_s):
            raise ValueError(f"Observation.t_s: must be finite or None, got {self.t_s}")

    @classmethod
    def from_scene(cls, scene: Scene, sample: Sample | None = None, privileged: bool = False,
                   images: dict[str, np.ndarray | bytes] | None = None,
                   t_s: float | None = None) -> Observation:
        """The public view of ``scene``; the cameras of ``sample`` (its JPEGs) unless ``images``
        are given; the expert future only when ``privileged``."""
        public = replace(scene, objects_future=None, expert=None)
        if images is None:
            images = sample_images(sample) if sample is not None else {}
        return cls(public, dict(images), t_s, scene.expert if privileged else None)


def sample_images(sample: Sample) -> dict[str, bytes]:
    """The cameras a dataset sample carries, as JPEG bytes by camera name."""
    out = {}
    for camera in CAMERAS:
        data = getattr(sample, f"image_{camera}", None)
        if data:
            out[camera] = data
    return out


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
