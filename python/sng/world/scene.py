"""One scene: a map, a route, SUMO traffic, the expert driving it; samples at 2 Hz.

``run_scene`` simulates at 10 Hz, records the ego (expert) and the world, and afterwards turns
every 2 Hz frame that has 2 s of history and 4 s of future into a ``sng.sample.Sample``.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from sng.sample import FUTURE_POSES, HISTORY_FRAMES, Sample
from sng.world.camera import FRONT_CAMERA, REAR_CAMERA, Camera
from sng.world.expert import Environment, ExpertDriver, ExpertParams, ExpertState
from sng.world.network import RoadNetwork
from sng.world.render import CameraRenderer, MapRaster
from sng.world.routing import (
    ACTION_ENTER_ROUNDABOUT,
    ACTION_TURN_LEFT,
    ACTION_TURN_RIGHT,
    ACTION_U_TURN,
    RoutePlan,
    random_route,
)
from sng.world.sim import STEP_S, TrafficSim

STEPS_PER_FRAME = 5            # 10 Hz simulation, 2 Hz samples
OBJECT_RADIUS_M = 80.0         # [m] objects kept in a sample
LOCAL_RADIUS_M = 60.0          # [m] drivable area / lanes / lights kept in a sample
JPEG_QUALITY = 85


@dataclass
class SceneSpec:
    map_path: str
    seed: int
    vehicles: int = 80             # [-] background vehicles (capped at one per 50 m of lane)
    max_duration_s: float = 90.0   # [s]
    route_edges: list[str] | None = None
    min_route_m: float = 250.0
    max_route_m: float = 900.0
    rear_camera: bool = False
    camera: Camera = field(default_factory=lambda: FRONT_CAMERA)
    scenario: str | None = None    # closed loop: a staged event (sng.world.scenarios.SCENARIOS)


class WorldCache:
    """Per-process cache of networks and map rasters (building them costs ~0.5 s per map)."""

    def __init__(self) -> None:
        self._nets: dict[str, RoadNetwork] = {}
        self._rasters: dict[str, MapRaster] = {}

    def net(self, path: str) -> RoadNetwork:
        if path not in self._nets:
            self._nets[path] = RoadNetwork(path)
        return self._nets[path]

    def raster(self, path: str) -> MapRaster:
        if path not in self._rasters:
            self._rasters[path] = MapRaster(self.net(path))
        return self._rasters[path]


def route_command(plan: RoutePlan, pose: np.ndarray, s: float) -> int:
    """NAVSIM driving command from the SNG core (one implementation, in C++)."""
    from sng import core

    route = core_route(plan)
    return int(core.DrivingCommand(route, core.Pose2(float(pose[0]), float(pose[1]),
                                                     float(pose[2])), float(s)))


_route_cache: dict[int, object] = {}


def core_route(plan: RoutePlan):
    """The SNG core's ``Route`` for a plan (cached per plan object)."""
    from sng import core

    key = id(plan)
    if key not in _route_cache:
        _route_cache.clear()
        mans = [core.Maneuver(float(m[0]), int(m[1]), int(m[2]), int(m[3]))
                for m in plan.maneuvers]
        _route_cache[key] = (plan, core.Route(plan.xy, mans))
    return _route_cache[key][1]


def to_ego(pose: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """World (x, y[, yaw]) rows into the ego frame of ``pose``."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    d = pts[..., :2] - pose[:2]
    out = np.stack([d[..., 0] * c + d[..., 1] * s, -d[..., 0] * s + d[..., 1] * c], -1)
    if pts.shape[-1] >= 3:
        yaw = np.arctan2(np.sin(pts[..., 2] - pose[2]), np.cos(pts[..., 2] - pose[2]))
        out = np.concatenate([out, yaw[..., None]], -1)
    return out


@dataclass
class _Frame:
    t: float
    step: int
    objects: np.ndarray
    lights: np.ndarray
    yielding: bool
    stopped_for_light: bool


def start_speed(expert: ExpertDriver, s0: float, cap_mps: float = 6.0) -> float:
    """Initial ego speed: at most cap_mps and the curve speed limit of the first 40 m."""
    geo = expert.geo
    window = (geo.s >= s0) & (geo.s <= s0 + 40.0)
    return float(min(cap_mps, geo.v_profile[window].min() if window.any() else 0.0))


def simulate(spec: SceneSpec, cache: WorldCache) -> tuple[RoutePlan, np.ndarray, list[_Frame],
                                                          np.ndarray]:
    """Run the scene. Returns the plan, ego log (N, 10) at 10 Hz, 2 Hz frames, emergency flags.

    Ego log columns: t, x, y, yaw, vx, vy, ax, ay, yaw_rate, s.
    """
    if spec.scenario is not None:
        raise ValueError(f"SceneSpec.scenario: {spec.scenario!r} is staged by the closed-loop "
                         f"world only (sng.world.closed_loop); dataset scenes take None")
    rn = cache.net(spec.map_path)
    rng = random.Random(f"scene-{spec.seed}")
    if spec.route_edges:
        from sng.world.routing import plan_route

        plan = plan_route(rn, list(spec.route_edges))
    else:
        plan = random_route(rn, rng, spec.min_route_m, spec.max_route_m)
    params = ExpertParams()
    expert = ExpertDriver(plan, params, STEP_S)
    s0 = 5.0
    st = ExpertState(s=s0, v=start_speed(expert, s0), a=0.0)
    sim = TrafficSim(rn, spec.seed, spec.vehicles, params.ego_length, params.ego_width,
                     params.rear_overhang)
    log, frames, emerg = [], [], []
    stuck = 0.0
    with sim:
        k0 = expert.kinematics(st)
        sim.add_ego(plan.edges, k0["x"], k0["y"], k0["yaw"], st.v)
        sim.clear_around(k0["x"], k0["y"], 40.0)
        step = 0
        while True:
            kin = expert.kinematics(st)
            objs = sim.objects()
            obj_lanes, obj_signals = sim.object_lanes, sim.object_signals
            if len(objs):
                near = np.hypot(objs[:, 0] - kin["x"], objs[:, 1] - kin["y"]) < OBJECT_RADIUS_M
                objs = objs[near]
                obj_lanes = [ln for ln, keep in zip(obj_lanes, near) if keep]
                obj_signals = [sg for sg, keep in zip(obj_signals, near) if keep]
            lights = {i: sim.link_state(tls, link) for i, (sl, tls, link)
                      in enumerate(plan.stop_lines) if -10.0 < sl - st.s < 150.0}
            env = Environment(objs, lights, obj_lanes, obj_signals)
            log.append([sim.time, kin["x"], kin["y"], kin["yaw"], kin["vx"], kin["vy"], kin["ax"],
                        kin["ay"], kin["yaw_rate"], st.s])
            emerg.append(st.emergency)
            if step % STEPS_PER_FRAME == 0:
                frames.append(_Frame(sim.time, step, objs,
                                     sim.traffic_lights_near(kin["x"], kin["y"], LOCAL_RADIUS_M),
                                     st.yielding, st.stopped_for_light))
            done = st.s >= plan.length - params.ego_length or sim.time >= spec.max_duration_s
            if done and step % STEPS_PER_FRAME == 0:
                break
            st = expert.step(st, env)
            stuck = stuck + STEP_S if st.v < 0.1 else 0.0
            if stuck > 25.0:
                done = True
            kin = expert.kinematics(st)
            sim.place_ego(kin["x"], kin["y"], kin["yaw"], st.v)
            sim.step()
            step += 1
            if done and stuck > 25.0 and step % STEPS_PER_FRAME == 0:
                break
    return plan, np.asarray(log), frames, np.asarray(emerg)


def _tags(plan: RoutePlan, rn: RoadNetwork, s: float, frame: _Frame, future_ax: np.ndarray,
          emergency: bool, objects: np.ndarray, pose: np.ndarray, v: float) -> list[str]:
    tags = []
    ahead = 60.0
    near = [m for m in plan.maneuvers if -10.0 <= m[0] - s <= ahead]
    acts = {int(m[1]) for m in near}
    if acts & {ACTION_TURN_LEFT, ACTION_TURN_RIGHT, ACTION_U_TURN}:
        tags.append("turn")
    lane = plan.lane_id_at(s)
    edge = lane.rsplit("_", 1)[0]
    if ACTION_ENTER_ROUNDABOUT in acts or edge in rn.roundabout_edges:
        tags.append("roundabout")
    if any(a - 5.0 <= s <= b + 5.0 or 0 <= a - s <= 40.0 for a, b in plan.lane_changes):
        tags.append("early_lane_change")
    if any(-10.0 <= m - s <= 50.0 for m in plan.merges):
        tags.append("merge")
    if len(objects):
        rel = to_ego(pose, objects[:, :2])
        speed = np.hypot(objects[:, 6], objects[:, 7])
        beside = (np.abs(rel[:, 0]) < 6.0) & (np.abs(rel[:, 1]) > 2.0) & (np.abs(rel[:, 1]) < 5.0)
        if np.any(beside & (speed < v - 2.0)):
            tags.append("overtake")
    if emergency or (len(future_ax) and future_ax.min() < -3.0):
        tags.append("emergency_brake")
    if frame.yielding:
        tags.append("give_way")
    if frame.stopped_for_light or any(0.0 <= sl - s <= 60.0 for sl, _, _ in plan.stop_lines):
        tags.append("traffic_light")
    if not (acts - {2, 1}):
        tags.append("straight")
    if rn.net.hasEdge(edge) and rn.is_highway(edge):
        tags.append("highway")
    return tags


def encode_jpeg(rgb: np.ndarray, quality: int = JPEG_QUALITY) -> bytes:
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()


def run_scene(spec: SceneSpec, cache: WorldCache | None = None, map_name: str | None = None
              ) -> list[Sample]:
    """Simulate one scene and return its samples (2 Hz, each with 2 s history, 4 s future)."""
    cache = cache or WorldCache()
    rn = cache.net(spec.map_path)
    plan, log, frames, emerg = simulate(spec, cache)
    raster = cache.raster(spec.map_path)
    front = CameraRenderer(raster, spec.camera)
    rear = CameraRenderer(raster, REAR_CAMERA) if spec.rear_camera else None
    name = map_name or Path(spec.map_path).name.replace(".net.xml", "")
    scene_id = f"{name}-{spec.seed}"
    samples = []
    n_hist = HISTORY_FRAMES - 1
    for fi in range(n_hist, len(frames) - FUTURE_POSES):
        fr = frames[fi]
        row = log[fr.step]
        pose = row[1:4].copy()
        hist_rows = np.array([log[frames[fi - n_hist + j].step] for j in range(HISTORY_FRAMES)])
        hist = np.concatenate([to_ego(pose, hist_rows[:, 1:4]), hist_rows[:, 4:8]], 1)
        fut_rows = np.array([log[frames[fi + 1 + j].step] for j in range(FUTURE_POSES)])
        future = to_ego(pose, fut_rows[:, 1:4])
        objs = fr.objects
        obj_future = np.full((len(objs), FUTURE_POSES, 3), np.nan)
        for j in range(FUTURE_POSES):
            later = frames[fi + 1 + j].objects
            if len(later) == 0 or len(objs) == 0:
                continue
            idx = {int(i): r for r, i in enumerate(later[:, 9])}
            for o in range(len(objs)):
                r = idx.get(int(objs[o, 9]))
                if r is not None:
                    obj_future[o, j] = later[r, :3]
        s = float(row[9])
        span = log[fr.step:frames[fi + FUTURE_POSES].step + 1]
        lanes = rn.lanes_near(pose[0], pose[1], LOCAL_RADIUS_M)
        img = front.render(pose, objs, fr.lights)
        sample = Sample(
            scene_id=scene_id, map_name=name, t=float(fr.t),
            image_front=encode_jpeg(img), camera_front=spec.camera.K,
            camera_front_extrinsics=spec.camera.extrinsics,
            ego_pose=pose, ego_state=row[4:8].copy(), ego_history=hist,
            yaw_rate=float(row[8]), route_xy=plan.xy, maneuvers=plan.maneuvers,
            command=route_command(plan, pose, s), future=future, objects=objs,
            objects_future=obj_future,
            drivable_area=rn.local_drivable(pose[0], pose[1], LOCAL_RADIUS_M),
            lanes=[g.shape for g in lanes], lane_ids=[g.lane_id for g in lanes],
            traffic_lights=fr.lights, route_s=s,
            tags=_tags(plan, rn, s, fr, span[:, 6], bool(emerg[fr.step:fr.step + 40].any()),
                       objs, pose, float(row[4])),
            image_rear=encode_jpeg(rear.render(pose, objs, None)) if rear else None)
        samples.append(sample)
    return samples
