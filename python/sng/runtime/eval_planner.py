"""The C++ planner behind the evaluation's planner interface (sng.eval.planners.Planner).

    with CppPlanner(model="models/sng_vla_tiny.pt") as planner:
        plan = planner.plan(observation)      # (8, 3) ego frame, from sng_planner over LCM

Each ``plan()`` publishes the observation's sensors to a running ``sng_planner --lcm`` (route,
objects, the front camera: the closed-loop world's rendered frame (``observation.raw``, JPEG
encoded as a camera would send it), else the sample's JPEG, else a synthetic picture; then the
ego state) and returns the trajectory the node planned from exactly that ego state. An invalid
trajectory (stale or bad input) returns its stopping poses, or standing still when it has none,
and is counted in ``invalid``. The open-loop and closed-loop suites of sng.eval can therefore
score the C++ runtime like any Python planner.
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
from sng.runtime import messages, scenarios


class CppPlanner:
    name = "sng_planner_cpp"
    privileged = False
    needs_image = True  # the closed-loop world renders the front camera for it

    def __init__(self, model: str | Path, url: str | None = None, num_threads: int = 1,
                 timeout_s: float = 5.0) -> None:
        bus.ensure_multicast_route()
        from sng.training.export import model_cameras
        self.cameras = model_cameras(model)   # the closed-loop world renders these for it
        self.url = url or bus.test_url(40000 + (id(self) >> 4) % 20000)
        self.timeout_s = timeout_s
        self.invalid = 0
        self._tmp = Path(tempfile.mkdtemp(prefix="sng_planner_"))
        cfg = self._tmp / "planner.cfg"
        # the evaluation's clock is simulated: ages are checked on arrival, so keep them loose
        # trigger = ego_state: the node plans once per published ego state, not on a timer
        cfg.write_text(f"lcm_url = {self.url}\ntrigger = ego_state\nnum_threads = {num_threads}\n"
                       "max_ego_state_age_ms = 1000\nmax_image_age_ms = 1000\n"
                       "max_objects_age_ms = 1000\n")
        self.proc = subprocess.Popen([str(sng.build_dir() / "bin" / "sng_planner"), "--lcm",
                                      "--config", str(cfg), "--model", str(model)],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        if "ready" not in line:
            raise RuntimeError(f"sng_planner did not start: {self.proc.stderr.read()}")
        self.lc = lcm.LCM(self.url)
        self._got: dict[int, object] = {}
        self.lc.subscribe("TRAJECTORY", self._on_traj)
        self._utime = 1_000_000
        self._routes: dict[bytes, int] = {}
        self._image = messages.image_msg(0, rgb=scenarios.synthetic_camera_image(512, 256))

    def _on_traj(self, _channel: str, data: bytes) -> None:
        m = sng.trajectory_t.decode(data)
        self._got[m.ego_state_utime] = m

    def _route_id(self, route_xy: np.ndarray) -> int:
        key = hashlib.sha1(np.ascontiguousarray(route_xy, dtype=float).tobytes()).digest()
        if key not in self._routes:
            self._routes[key] = len(self._routes) + 1
        return self._routes[key]

    def plan(self, observation) -> np.ndarray:
        scene, sample = observation.scene, observation.sample
        self._utime += 100_000
        u = self._utime
        rid = self._route_id(scene.route_xy)
        self.lc.publish("ROUTE", messages.route_msg(rid, rid, scene.route_xy,
                                                    scene.maneuvers).encode())
        self.lc.publish("OBJECTS", messages.objects_msg(u, scene.objects).encode())
        raw = getattr(observation, "raw", None)
        if raw is not None and getattr(raw, "image_front", None) is not None:
            image = messages.image_msg(u, rgb=raw.image_front)
        elif sample is not None and sample.image_front:
            image = messages.image_msg(u, jpeg=sample.image_front)
        else:
            image = self._image
            image.utime = u
        self.lc.publish("CAMERA_FRONT", image.encode())
        narrow = getattr(raw, "image_front_narrow", None)  # world rendered its narrow camera
        if narrow is not None:
            self.lc.publish("CAMERA_FRONT_NARROW", messages.image_msg(u, rgb=narrow).encode())
        x, y, yaw = scene.ego_pose
        vx, vy, ax, ay = scene.ego_state
        self.lc.publish("EGO_STATE", messages.ego_state_msg(u, x, y, yaw, vx, vy, ax, ay).encode())
        deadline = time.monotonic() + self.timeout_s
        while u not in self._got:
            if time.monotonic() > deadline or self.proc.poll() is not None:
                raise TimeoutError(f"sng_planner: no trajectory within {self.timeout_s} s")
            self.lc.handle_timeout(10)
        m = self._got.pop(u)
        self._got.clear()
        poses = messages.trajectory_poses(m)[:, :3]
        if not m.valid:
            self.invalid += 1
            if len(poses) != 8:
                poses = np.zeros((8, 3))
        return poses

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(10)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
