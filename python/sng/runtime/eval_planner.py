"""The C++ planner behind the evaluation's planner interface (sng.eval.planners.Planner).

    with CppPlanner(model="models/sng_vla_tiny.pt") as planner:
        plan = planner.plan(observation)      # (8, 3) ego frame, from sng_planner over LCM

Each ``plan()`` publishes the observation's sensors to a running ``sng_planner --lcm`` through
``messages.InputPublisher`` (route, objects, traffic lights, the cameras of
``observation.images``: the closed-loop world's rendered frames, JPEG encoded as a camera would
send them, or the sample's JPEGs, else a synthetic front picture; then the ego state) and
returns the trajectory the node planned from exactly that ego state. An invalid trajectory
(stale or bad input) returns its stopping poses, or standing still when it has none, and is
counted in ``invalid``. The open-loop and closed-loop suites of sng.eval can therefore score
the C++ runtime like any Python planner.

``guard=False`` runs the node with ``guard_enabled = false`` (the model alone, with the FCL
check's braking); ``config`` adds config-file lines (``key = value``). Who drove each plan
(``messages.driver``: model, guard, brake, none) is counted per route (``route_stats()``, reset
by ``bind_world``) and in all (``driver_counts``); so is why the model's plan was not driven or
the plan is invalid, by kind of reason (``messages.reason_kind``, "none: " before an invalid
plan's: ``route_reasons()``, ``reason_counts``). ``noise`` (sng.runtime.input_noise) perturbs
the published inputs as a real car's would be, seeded per route by the world's scene seed and
``noise_seed``. Message utimes follow the observation's simulated time (``observation.t_s``),
so a late object list is older by the simulated time that passed, as the node expects.
"""

from __future__ import annotations

import hashlib
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Self

import lcm
import numpy as np

import sng
from sng import bus
from sng.eval import handmade
from sng.runtime import messages
from sng.runtime.input_noise import InputNoise, NoisyInputs

ROUTE_UTIME_GAP_US = 10_000_000   # [us] utimes of a new route start this far past the last


class CppPlanner:
    privileged = False
    needs_image = True  # the closed-loop world renders the front camera for it

    def __init__(self, model: str | Path, url: str | None = None, num_threads: int = 1,
                 timeout_s: float = 5.0, guard: bool = True, name: str = "sng_planner_cpp",
                 config: str = "", noise: InputNoise | None = None,
                 noise_seed: int = 0) -> None:
        bus.ensure_multicast_route()
        self.name = name
        from sng.training.export import model_cameras
        self.cameras = model_cameras(model)   # the closed-loop world renders these for it
        self.url = url or bus.test_url(40000 + (id(self) >> 4) % 20000)
        self.timeout_s = timeout_s
        self.guard = guard
        self.config = config  # extra config-file lines, for the report
        self.invalid = 0
        self.noise = noise if noise is not None and noise.active else None
        self.noise_seed = int(noise_seed)
        self._noisy = NoisyInputs(self.noise, self.noise_seed) if self.noise else None
        self.driver_counts = {d: 0 for d in messages.DRIVERS}
        self.reason_counts: dict[str, int] = {}   # plans the model did not drive, per reason
        self._route_reasons: dict[str, int] = {}
        self.skipped = 0  # replans without a plan from the node (ego state lost on the way)
        self._route_counts = dict(self.driver_counts)
        self._route_skipped = 0
        self._tmp = Path(tempfile.mkdtemp(prefix="sng_planner_"))
        cfg = self._tmp / "planner.cfg"
        # the evaluation's clock is simulated: ages are checked on arrival, so keep them loose
        # trigger = ego_state: the node plans once per published ego state, not on a timer
        cfg.write_text(f"lcm_url = {self.url}\ntrigger = ego_state\nnum_threads = {num_threads}\n"
                       "max_ego_state_age_ms = 1000\nmax_image_age_ms = 1000\n"
                       "max_objects_age_ms = 1000\nmax_traffic_lights_age_ms = 1000\n"
                       f"guard_enabled = {str(guard).lower()}\n"
                       + config + ("\n" if config and not config.endswith("\n") else ""))
        # The node's log goes to a file: a pipe nobody reads fills up (64 KiB) and then blocks
        # the node in its next log line (one per change of status, often with the guard).
        self.stderr_path = self._tmp / "sng_planner.log"
        self._stderr = open(self.stderr_path, "w")  # noqa: SIM115 (closed in close())
        self.proc = subprocess.Popen([str(sng.build_dir() / "bin" / "sng_planner"), "--lcm",
                                      "--config", str(cfg), "--model", str(model)],
                                     stdout=subprocess.PIPE, stderr=self._stderr, text=True)
        line = self.proc.stdout.readline()
        if "ready" not in line:
            self.proc.wait(10)
            raise RuntimeError(f"sng_planner did not start: {self.log_tail()}")
        self.lc = lcm.LCM(self.url)
        self._got: dict[int, object] = {}
        self.lc.subscribe("TRAJECTORY", self._on_traj)
        self._utime = 1_000_000
        self._utime_base = 0          # [us] added to the simulated time of the current route
        self._routes: dict[bytes, int] = {}
        self._publisher = messages.InputPublisher(
            self.lc, noise=self._noisy,
            fallback_image=messages.image_msg(0, rgb=handmade.synthetic_camera_image(512, 256)))
        self._last: tuple | None = None  # (plan, true pose, sim time, speed) of the last plan
        self.last_trajectory = None      # the trajectory_t of the last plan (None: skipped)

    def _on_traj(self, _channel: str, data: bytes) -> None:
        m = sng.trajectory_t.decode(data)
        self._got[m.ego_state_utime] = m

    def _route_id(self, route_xy: np.ndarray) -> int:
        key = hashlib.sha1(np.ascontiguousarray(route_xy, dtype=float).tobytes()).digest()
        if key not in self._routes:
            self._routes[key] = len(self._routes) + 1
        return self._routes[key]

    def bind_world(self, world) -> None:
        """A new closed-loop route: per-route counts and noise state start again."""
        self._route_counts = {d: 0 for d in messages.DRIVERS}
        self._route_skipped = 0
        self._route_reasons = {}
        self._last = None
        self._utime_base = self._utime + ROUTE_UTIME_GAP_US
        if self._noisy is not None:
            seed = int(getattr(getattr(world, "spec", None), "seed", 0))
            self._noisy.reset(np.random.SeedSequence([self.noise_seed, seed]).generate_state(1)[0])

    def route_stats(self) -> dict[str, int]:
        """Plans of the current route by who drove them, and the replans with no plan."""
        return {**self._route_counts, "skipped": self._route_skipped}

    def route_reasons(self) -> dict[str, int]:
        """Plans of the current route the model did not drive, per kind of reason (the guard's
        and braking's "guard: ...", "brake: ...", an invalid plan's "none: ...")."""
        return dict(self._route_reasons)

    def _next_utime(self, t: float | None) -> int:
        u = self._utime + 100_000
        if t is not None:
            u = max(self._utime + 1, self._utime_base + round(float(t) * 1e6))
        self._utime = u
        return u

    def plan(self, observation) -> np.ndarray:
        scene = observation.scene
        u = self._next_utime(observation.t_s)
        rid = self._route_id(scene.route_xy)
        pose, vx = np.asarray(scene.ego_pose, float), float(scene.ego_state[0])
        if not self._publisher.publish(u, observation,
                                       messages.route_msg(rid, rid, scene.route_xy,
                                                          scene.maneuvers)):
            return self._skip(pose, u)
        deadline = time.monotonic() + self.timeout_s
        while u not in self._got:
            if time.monotonic() > deadline or self.proc.poll() is not None:
                raise TimeoutError(f"sng_planner: no trajectory within {self.timeout_s} s "
                                   f"(exit code {self.proc.poll()}); its log ends: "
                                   + self.log_tail())
            self.lc.handle_timeout(10)
        m = self._got.pop(u)
        self._got.clear()
        self.last_trajectory = m
        who = messages.driver(m)
        self.driver_counts[who] += 1
        self._route_counts[who] += 1
        if who != "model":
            kind = messages.reason_kind(m.reason or "no reason given")
            kind = kind if who in ("guard", "brake") else f"none: {kind}"
            self.reason_counts[kind] = self.reason_counts.get(kind, 0) + 1
            self._route_reasons[kind] = self._route_reasons.get(kind, 0) + 1
        poses = messages.trajectory_poses(m)[:, :3]
        if not m.valid:
            self.invalid += 1
            if len(poses) != 8:
                poses = np.zeros((8, 3))
        self._last = (poses, pose, u * 1e-6, vx)
        return poses

    def _skip(self, pose: np.ndarray, u: int) -> np.ndarray:
        """No ego state reached the node: the car goes on with its last plan, shifted to now."""
        from sng.eval.closed_loop import shift_plan

        self.skipped += 1
        self._route_skipped += 1
        self.last_trajectory = None
        if self._last is None:
            return np.zeros((8, 3))
        plan, plan_pose, plan_t, plan_v = self._last
        return shift_plan(plan, plan_pose, pose, u * 1e-6 - plan_t, plan_v)

    def log_tail(self, lines: int = 5) -> str:
        """The last lines of the node's log (stderr)."""
        self._stderr.flush()
        return " | ".join(self.stderr_path.read_text(errors="replace").splitlines()[-lines:])

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)
        self._stderr.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
