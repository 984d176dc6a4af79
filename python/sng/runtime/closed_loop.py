"""A kinematic closed loop around ``sng_planner --lcm``, for scenario tests and the demo.

Each step (``dt_s`` of simulated time) publishes the world's sensors over LCM through
``messages.InputPublisher`` (ego_state_t, route_t, image_t, object_list_t, traffic_light_list_t,
route_lanes_t when the scenario has ``route_lanes``;
objects move at constant velocity, lights keep the scenario's states), waits for the trajectory the
planner made from exactly that ego state (matching ``ego_state_utime``), and moves the ego along it
for ``dt_s``: a vehicle that tracks the plan exactly. An invalid trajectory makes the ego brake
straight ahead at ``invalid_decel_mps2``, as a vehicle's own safety layer would. With
``ego_motion`` (``sng.ego_motion.EgoMotion``, e.g. ``sng.eval.simulation.TrackerEgo``, the
scorer's tracker, as in the SUMO closed loop) the ego follows the plan through that model
instead; a trajectory that is invalid or not 8 poses 0.5 s apart goes to it as None (it brakes).

Scenarios are data (openpilot style): a route, a start state, objects, a duration and checks.
Each step's input is the planner-visible ``sng.eval.planners.Observation`` of the evaluation (a
hand-made ``Scene`` from ``sng.eval.handmade.route_scene``, the camera picture, the time), so
this loop, the SUMO closed loop and open-loop evaluation describe a planner's input one way.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import lcm
import numpy as np

import sng
from sng import sample as S
from sng.ego_motion import EgoMotion
from sng.eval import handmade
from sng.eval.planners import Observation
from sng.eval.scene import Scene
from sng.runtime import messages

#: [us] simulated clock origin of a run (any value works; far from 0 so 0 can mean "none").
UTIME0 = 1_000_000_000_000


@dataclass
class Step:
    t: float                 # [s] simulated time of the step
    ego: np.ndarray          # (4,) world x, y, yaw, speed before the step
    trajectory: object       # trajectory_t planned from that ego state
    sng: object | None       # sng_t of the same cycle (None if it was missed)


@dataclass
class Run:
    scenario: Scenario
    steps: list[Step] = field(default_factory=list)

    @property
    def ego(self) -> np.ndarray:
        """(n, 4) world x, y, yaw, speed at each step."""
        return np.array([s.ego for s in self.steps]).reshape(-1, 4)

    def statuses(self) -> list[int]:
        return [s.trajectory.status for s in self.steps]

    def objects_at(self, t: float) -> np.ndarray:
        return objects_at(self.scenario.objects, t)


Check = Callable[[Run], "str | None"]  # returns a failure message, None when it passes


@dataclass
class Scenario:
    name: str
    route_xy: np.ndarray                 # (P, 2) world centerline
    maneuvers: np.ndarray                # (K, 4) MAN_* columns
    start: tuple[float, float, float, float]  # world x, y, yaw, speed [m/s]
    duration_s: float
    objects: np.ndarray = field(default_factory=lambda: np.zeros((0, S.OBJECT_COLUMNS)))
    checks: list[Check] = field(default_factory=list)
    route_id: int = 1
    # (n, 3) stop line x, y [m] world and state (0 red, 1 yellow, 2 green) as
    # Scene.traffic_lights; each light's direction comes from `lanes`, the lanes ending there
    traffic_lights: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    lanes: list[np.ndarray] = field(default_factory=list)  # (n, 2) world lane centerlines
    # (K, 4) [s0, s1, left_offset_m, right_offset_m]: the same-direction lanes beside the route
    # (route_lanes_t, Scene.route_lanes); None: no route_lanes_t is sent
    route_lanes: np.ndarray | None = None

    def scene_at(self, t: float, ego: np.ndarray) -> Scene:
        """The scene at t [s] with the ego at (x, y, yaw, speed): objects moved on at constant
        velocity, the scenario's lights, lanes and route lanes."""
        scene = handmade.route_scene(f"{self.name}@{t:.1f}", self.route_xy, self.maneuvers,
                                     (ego[0], ego[1], ego[2]), ego[3],
                                     objects_at(self.objects, t))
        return replace(scene, traffic_lights=self.traffic_lights, lanes=list(self.lanes),
                       route_lanes=self.route_lanes)


def objects_at(objects: np.ndarray, t: float) -> np.ndarray:
    out = np.array(objects, dtype=float).reshape(-1, S.OBJECT_COLUMNS)
    out[:, S.OBJ_X] += out[:, S.OBJ_VX] * t
    out[:, S.OBJ_Y] += out[:, S.OBJ_VY] * t
    return out


def advance(ego: np.ndarray, trajectory, dt_s: float, invalid_decel_mps2: float) -> np.ndarray:
    """The ego (x, y, yaw, speed) after dt_s of tracking `trajectory` exactly."""
    x, y, yaw, v = ego
    p = messages.trajectory_poses(trajectory)
    if trajectory.valid and len(p) >= 2:
        # Quadratic through (0, origin), (t1, pose 1), (t2, pose 2) in the ego frame.
        t1, t2 = p[0, 3], p[1, 3]
        q = np.array([[t1, t1 * t1], [t2, t2 * t2]])
        ax_, bx = np.linalg.solve(q, p[:2, 0])
        ay_, by = np.linalg.solve(q, p[:2, 1])
        lx, ly = ax_ * dt_s + bx * dt_s ** 2, ay_ * dt_s + by * dt_s ** 2
        vx, vy = ax_ + 2 * bx * dt_s, ay_ + 2 * by * dt_s
        speed = math.hypot(vx, vy) if vx > 0 else 0.0
        # heading: along the plan's velocity at dt_s (its pose yaw when standing still)
        dyaw = math.atan2(vy, vx) if speed > 0.05 else p[0, 2] * dt_s / t1
    else:
        speed = max(0.0, v - invalid_decel_mps2 * dt_s)
        lx, ly, dyaw = 0.5 * (v + speed) * dt_s, 0.0, 0.0
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([x + c * lx - s * ly, y + s * lx + c * ly, yaw + dyaw, speed])


class ClosedLoop:
    """Drives scenarios against a running planner on `url` (channels as in the planner config)."""

    def __init__(self, url: str, image_rgb: np.ndarray, channels: dict[str, str] | None = None,
                 dt_s: float = 0.1, step_timeout_s: float = 10.0,
                 invalid_decel_mps2: float = 4.0, extra_cameras: tuple[str, ...] = (),
                 ego_motion: EgoMotion | None = None) -> None:
        """``extra_cameras``: cameras besides the front one a model reads (``model.cameras``,
        e.g. "front_narrow"): the same picture is published on CAMERA_<NAME> for each."""
        ch = {**messages.INPUT_CHANNELS, "trajectory": "TRAJECTORY", "sng": "SNG"}
        ch.update(channels or {})
        self.ch = ch
        self.lc = lcm.LCM(url)
        self.dt_s = dt_s
        self.step_timeout_s = step_timeout_s
        self.invalid_decel_mps2 = invalid_decel_mps2
        self.ego_motion = ego_motion
        self.image_rgb = image_rgb
        self.cameras = ("front", *extra_cameras)
        self.publisher = messages.InputPublisher(self.lc, channels=ch)
        self._traj: dict[int, object] = {}
        self._sng: dict[int, object] = {}
        self.lc.subscribe(ch["trajectory"], self._on_traj)
        self.lc.subscribe(ch["sng"], self._on_sng)

    def _on_traj(self, _channel: str, data: bytes) -> None:
        m = sng.trajectory_t.decode(data)
        self._traj[m.ego_state_utime] = m

    def _on_sng(self, _channel: str, data: bytes) -> None:
        m = sng.sng_t.decode(data)
        self._sng[m.ego_state_utime] = m

    def observation(self, scenario: Scenario, t: float, ego: np.ndarray) -> Observation:
        """What the node is sent at t: the scenario's scene, the camera picture (on every
        camera), the time."""
        return Observation(scenario.scene_at(t, ego),
                           images={c: self.image_rgb for c in self.cameras}, t_s=t)

    def publish(self, utime: int, observation: Observation, route) -> None:
        """The observation's messages (utime on all), the route first, the ego state last. The
        picture is JPEG encoded once (the loop's picture is fixed)."""
        self.publisher.publish(utime, observation, route)

    def _move(self, ego: np.ndarray, trajectory) -> np.ndarray:
        """The ego (x, y, yaw, speed) after dt_s along the trajectory."""
        if self.ego_motion is None:
            return advance(ego, trajectory, self.dt_s, self.invalid_decel_mps2)
        p = messages.trajectory_poses(trajectory)
        plan = None
        if (trajectory.valid and p.shape == (S.FUTURE_POSES, 4)
                and np.allclose(p[:, 3], S.FUTURE_DT_S * np.arange(1, S.FUTURE_POSES + 1))):
            plan = p[:, :3]
        moved = self.ego_motion.step(ego[:3], float(ego[3]), plan, self.dt_s)
        return np.array([*moved.pose, moved.speed_mps])

    def run(self, scenario: Scenario) -> Run:
        route = messages.route_msg(UTIME0, scenario.route_id, scenario.route_xy,
                                   scenario.maneuvers)
        ego = np.array(scenario.start, dtype=float)
        if self.ego_motion is not None:
            self.ego_motion.reset(float(ego[3]))
        run = Run(scenario)
        steps = round(scenario.duration_s / self.dt_s)
        for k in range(steps):
            t = k * self.dt_s
            utime = UTIME0 + round(t * 1e6)
            self.publish(utime, self.observation(scenario, t, ego), route)
            deadline = time.monotonic() + self.step_timeout_s
            while utime not in self._traj:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"{scenario.name}: no trajectory for the ego state of "
                                       f"t={t:.1f} s within {self.step_timeout_s} s")
                self.lc.handle_timeout(10)
            traj = self._traj.pop(utime)
            deadline = time.monotonic() + 0.5  # its sng_t follows right behind
            while utime not in self._sng and time.monotonic() < deadline:
                self.lc.handle_timeout(10)
            run.steps.append(Step(t, ego.copy(), traj, self._sng.pop(utime, None)))
            ego = self._move(ego, traj)
            self._traj.clear()
        return run


def failures(run: Run) -> list[str]:
    """Messages of the scenario's checks that failed."""
    out = []
    for check in run.scenario.checks:
        msg = check(run)
        if msg:
            out.append(f"{run.scenario.name}: {msg}")
    return out
