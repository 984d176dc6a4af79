"""One scene: a map, a route, SUMO traffic, the expert driving it; samples at 2 Hz.

``run_scene`` simulates at 10 Hz, records the ego (expert) and the world, and afterwards turns
every 2 Hz frame that has 2 s of history and 4 s of future into a ``sng.sample.Sample``. With
``SceneSpec.sampling`` (the junction recipe, ``sng.world.sampling``) the world is recorded at
every step instead, any 10 Hz step can become a sample (at a rate set by its maneuver and
situation), routes are chosen for their maneuvers, the scene ends soon after the route's last
maneuver, and recovery samples are added. History and future keep their 0.5 s spacing.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from sng import core
from sng.enums import Action
from sng.geometry import world_to_ego
from sng.sample import FUTURE_DT_S, FUTURE_POSES, HISTORY_FRAMES, OBJ_ID, OBJ_VX, OBJ_VY, Sample
from sng.world import maps
from sng.world import sampling as smp
from sng.world.camera import FRONT_CAMERA, REAR_CAMERA, Camera
from sng.world.ego_log import EgoLog
from sng.world.expert import Environment, ExpertDriver, ExpertParams, ExpertState
from sng.world.network import HIGHWAY_SPEED_MPS, RoadNetwork
from sng.world.render import CameraRenderer, MapRaster
from sng.world.routing import NoRouteError, RoutePlan, plan_route, random_route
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
    narrow_camera: Camera | None = None  # also render this camera (camera.FRONT_NARROW_CAMERA)
    sampling: smp.Sampling | None = None  # the junction recipe (None: every 2 Hz frame)
    # routes of these scene families only (sampling.SCENE_FAMILIES; None: any route)
    families: tuple[str, ...] | None = None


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


def route_speed_limit_mps(plan: RoutePlan, s: float) -> float:
    """[m/s] speed limit of the ego's lane at arc length s of its route: the limit of the route's
    lane there (an internal lane inside a junction), as the expert drives it. The one definition
    of a sample's (Sample.speed_limit_mps) and of the closed loop's scene."""
    return float(np.interp(s, plan.s, plan.speed_limit))


def route_command(plan: RoutePlan, pose: np.ndarray, s: float) -> int:
    """NAVSIM driving command from the SNG core (one implementation, in C++)."""
    route = core_route(plan)
    return int(core.DrivingCommand(route, core.Pose2(float(pose[0]), float(pose[1]),
                                                     float(pose[2])), float(s)))


_route_cache: dict[int, object] = {}


def core_route(plan: RoutePlan):
    """The SNG core's ``Route`` for a plan (cached per plan object)."""
    key = id(plan)
    if key not in _route_cache:
        _route_cache.clear()
        mans = [core.Maneuver(float(m[0]), int(m[1]), int(m[2]), int(m[3]))
                for m in plan.maneuvers]
        _route_cache[key] = (plan, core.Route(plan.xy, mans))
    return _route_cache[key][1]


@dataclass
class Frame:
    t: float
    step: int
    objects: np.ndarray
    lights: np.ndarray
    yielding: bool
    stopped_for_light: bool
    route_lights: dict[int, str] = field(default_factory=dict)  # stop-line index -> r/y/g
    ring_busy: bool = False
    lead_gap_m: float = math.inf
    lead_speed: float = 0.0


def start_speed(expert: ExpertDriver, s0: float, cap_mps: float = 6.0) -> float:
    """Initial ego speed: at most cap_mps and the curve speed limit of the first 40 m."""
    geo = expert.geo
    window = (geo.s >= s0) & (geo.s <= s0 + 40.0)
    return float(min(cap_mps, geo.v_profile[window].min() if window.any() else 0.0))


def draw_route(rn: RoadNetwork, rng: random.Random, min_route_m: float, max_route_m: float,
               families: tuple[str, ...] | None = None) -> RoutePlan:
    """A random route (``routing.random_route``) of [min_route_m, max_route_m], of one of the
    scene ``families`` when given (``sampling.scene_families``; a motorway-only choice starts
    on a highway edge). No such route: a ValueError naming the families and the map."""
    fams = smp.check_families(families)
    if fams is None:
        return random_route(rn, rng, min_route_m, max_route_m)
    origins = None
    if fams == ("motorway",):
        origins = {e.getID() for e in rn.drivable_edges if rn.is_highway(e.getID())}
        if not origins:
            raise NoRouteError(f"families: motorway: {rn.path.name} has no highway edge "
                               f"(type motorway / trunk, or >= {HIGHWAY_SPEED_MPS} m/s)")
    try:
        return random_route(rn, rng, min_route_m, max_route_m, origins=origins,
                            accept=lambda plan: bool(smp.scene_families(plan, rn) & set(fams)))
    except NoRouteError:
        raise NoRouteError(f"families: no route of {min_route_m:g}-{max_route_m:g} m of the "
                           f"scene families {', '.join(fams)} found on {rn.path.name}") from None


def choose_route(rn: RoadNetwork, rng: random.Random, spec: SceneSpec) -> RoutePlan:
    """The scene's route: random (seeded; of ``spec.families`` when given, ``draw_route``), or
    with ``spec.sampling`` the one of ``route_candidates`` random routes that offers the most
    (``sampling.choose_route_score``; the first of equals)."""
    if spec.route_edges:
        return plan_route(rn, list(spec.route_edges))
    plan = draw_route(rn, rng, spec.min_route_m, spec.max_route_m, spec.families)
    if spec.sampling is None:
        return plan
    best, best_score = plan, smp.choose_route_score(plan)
    for _ in range(spec.sampling.route_candidates - 1):
        cand = draw_route(rn, rng, spec.min_route_m, spec.max_route_m, spec.families)
        score = smp.choose_route_score(cand)
        if score > best_score:
            best, best_score = cand, score
    return best


def simulate(spec: SceneSpec, cache: WorldCache) -> tuple[RoutePlan, EgoLog, list[Frame]]:
    """Run the scene. Returns the plan, the ego's log (``EgoLog``, one row per 0.1 s step) and
    the frames: 2 Hz (every STEPS_PER_FRAME steps), or every step with ``spec.sampling``.
    """
    if spec.scenario is not None:
        raise ValueError(f"SceneSpec.scenario: {spec.scenario!r} is staged by the closed-loop "
                         f"world only (sng.world.closed_loop); dataset scenes take None")
    rn = cache.net(spec.map_path)
    rng = random.Random(f"scene-{spec.seed}")
    plan = choose_route(rn, rng, spec)
    every = 1 if spec.sampling is not None else STEPS_PER_FRAME
    # the junction recipe ends the scene tail_m past the last maneuver, 4 s later
    cut_s = math.inf
    if spec.sampling is not None and len(plan.maneuvers):
        cut_s = max(sp.end_s for sp in smp.maneuver_spans(plan, rn)) + spec.sampling.tail_m
    cut_t = math.inf
    params = ExpertParams()
    expert = ExpertDriver(plan, params, STEP_S)
    s0 = 5.0
    st = ExpertState(s=s0, v=start_speed(expert, s0), a=0.0)
    sim = TrafficSim(rn, spec.seed, spec.vehicles, params.ego_length, params.ego_width,
                     params.rear_overhang)
    rows, frames, emerg = [], [], []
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
            rows.append([sim.time, kin["x"], kin["y"], kin["yaw"], kin["vx"], kin["vy"], kin["ax"],
                        kin["ay"], kin["yaw_rate"], st.s])
            emerg.append(st.emergency)
            if step % every == 0:
                frames.append(Frame(sim.time, step, objs,
                                     sim.traffic_lights_near(kin["x"], kin["y"], LOCAL_RADIUS_M),
                                     st.yielding, st.stopped_for_light, lights, st.ring_busy,
                                     st.lead_gap_m, st.lead_speed))
            if st.s >= cut_s and not math.isfinite(cut_t):
                cut_t = sim.time + FUTURE_POSES * 0.5 + 0.5
            done = (st.s >= plan.length - params.ego_length or sim.time >= spec.max_duration_s
                    or sim.time >= cut_t)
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
    return plan, EgoLog.from_steps(rows, emerg), frames


def sample_tags(plan: RoutePlan, rn: RoadNetwork, s: float, frame: Frame, future_ax: np.ndarray,
                emergency: bool, objects: np.ndarray, pose: np.ndarray, v: float) -> list[str]:
    """The scenario and situation tags (sample.TAGS) of a step at arc length s: ``frame`` the
    world and the expert's state then, ``future_ax`` the expert's accelerations over the next
    4 s, ``emergency`` whether it brakes beyond the comfort bounds in them."""
    tags = []
    ahead = 60.0
    near = [m for m in plan.maneuvers if -10.0 <= m[0] - s <= ahead]
    acts = {int(m[1]) for m in near}
    if acts & {Action.TURN_LEFT, Action.TURN_RIGHT, Action.U_TURN}:
        tags.append("turn")
    lane = plan.lane_id_at(s)
    edge = lane.rsplit("_", 1)[0]
    if Action.ENTER_ROUNDABOUT in acts or edge in rn.roundabout_edges:
        tags.append("roundabout")
    if smp.in_lane_change(plan, s):
        tags.append("early_lane_change")
    if any(-10.0 <= m - s <= 50.0 for m in plan.merges):
        tags.append("merge")
    if len(objects):
        rel = world_to_ego(objects[:, :2], pose)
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
    if not (acts - {Action.STRAIGHT, Action.NONE}):
        tags.append("straight")
    if rn.net.hasEdge(edge) and rn.is_highway(edge):
        tags.append("highway")
    return tags + smp.situations(plan, s, v, frame.route_lights, frame.stopped_for_light,
                                 frame.ring_busy, frame.lead_gap_m, frame.lead_speed)


def sample_steps(spec: SceneSpec, plan: RoutePlan, rn: RoadNetwork, log: EgoLog,
                 frames: list[Frame]) -> list[int]:
    """Steps that become samples: every 2 Hz frame with 2 s of history and 4 s of future, or
    with ``spec.sampling`` every step whose index is a multiple of its ``step_period``."""
    if spec.sampling is None:
        n_hist = HISTORY_FRAMES - 1
        return [frames[fi].step for fi in range(n_hist, len(frames) - FUTURE_POSES)]
    cfg = spec.sampling
    spans = smp.maneuver_spans(plan, rn)
    first = (HISTORY_FRAMES - 1) * STEPS_PER_FRAME
    horizon = FUTURE_POSES * STEPS_PER_FRAME
    last = frames[-1].step - horizon
    out = []
    for k in range(first, last + 1):
        fr = frames[k]
        s, v = float(log.s[k]), float(log.speed[k])
        tag, _, active = smp.next_maneuver(spans, s, float(log.s[k + horizon]))
        sit = smp.situations(plan, s, v, fr.route_lights, fr.stopped_for_light, fr.ring_busy,
                             fr.lead_gap_m, fr.lead_speed)
        if smp.in_lane_change(plan, s):
            sit.append("early_lane_change")
        still = smp.standing(v, float(log.s[k + horizon] - s))
        if k % smp.step_period(cfg, tag, active, sit, still) == 0:
            out.append(k)
    return out

# [m] farthest a vehicle moves between two 2 Hz poses (40 m/s); a longer step is a SUMO teleport
# (sim.py: a vehicle stuck for 20 s jumps ahead), not motion
MAX_OBJECT_STEP_M = 20.0
# [m] most a vehicle's 0.5 s step grows over the step before (from its speed for the first):
# 5 m/s^2 of acceleration adds 1.25 m, an instantaneous SUMO lane change ~3.5 m sideways; a
# car stuck in a queue that moves 18 m in one step has teleported
MAX_OBJECT_STEP_GROWTH_M = 6.0


def object_futures(objects: np.ndarray, later: list[np.ndarray]) -> np.ndarray:
    """(O, F, 3) world x, y, yaw of each of ``objects`` (O, 10) in the F later object lists
    (matched by OBJ_ID; NaN where gone), teleports dropped (``drop_teleports``)."""
    objs = np.asarray(objects, float).reshape(-1, 10)
    out = np.full((len(objs), len(later), 3), np.nan)
    for j, rows in enumerate(later):
        rows = np.asarray(rows, float).reshape(-1, 10)
        if len(rows) == 0 or len(objs) == 0:
            continue
        idx = {int(i): r for r, i in enumerate(rows[:, OBJ_ID])}
        for o in range(len(objs)):
            r = idx.get(int(objs[o, OBJ_ID]))
            if r is not None:
                out[o, j] = rows[r, :3]
    return drop_teleports(objs, out)


def drop_teleports(objects: np.ndarray, future: np.ndarray,
                   max_step_m: float = MAX_OBJECT_STEP_M,
                   max_growth_m: float = MAX_OBJECT_STEP_GROWTH_M) -> np.ndarray:
    """``future`` (O, F, 3) with every pose from an object's first jump on set to NaN (gone): a
    step between 2 Hz poses (the first from its current pose ``objects`` (O, 10)) longer than
    max_step_m, or longer than the step before by more than max_growth_m (the first step: than
    the object's speed x 0.5 s). A step next to a missing pose (out of range) is no jump. The
    scorer interpolates between 2 Hz poses, and a teleport would sweep its box across the road
    it jumped over."""
    objs = np.asarray(objects, float)
    poses = np.concatenate([objs[:, None, :2], future[..., :2]], axis=1)
    step = np.linalg.norm(np.diff(poses, axis=1), axis=-1)                  # (O, F), NaN: gone
    before = np.empty_like(step)
    before[:, :1] = (np.hypot(objs[:, OBJ_VX], objs[:, OBJ_VY]) * FUTURE_DT_S)[:, None]
    before[:, 1:] = step[:, :-1]                # NaN after a gap: only max_step_m applies
    with np.errstate(invalid="ignore"):
        jump = (step > max_step_m) | (step > before + max_growth_m)
    jumped = np.cumsum(jump, axis=1) > 0
    out = future.copy()
    out[jumped] = np.nan
    return out


def encode_jpeg(rgb: np.ndarray, quality: int = JPEG_QUALITY) -> bytes:
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()


def run_scene(spec: SceneSpec, cache: WorldCache | None = None, map_name: str | None = None
              ) -> list[Sample]:
    """Simulate one scene and return its samples (each with 2 s history, 4 s future)."""
    cache = cache or WorldCache()
    rn = cache.net(spec.map_path)
    plan, log, frames = simulate(spec, cache)
    raster = cache.raster(spec.map_path)
    front = CameraRenderer(raster, spec.camera)
    narrow = CameraRenderer(raster, spec.narrow_camera) if spec.narrow_camera else None
    rear = CameraRenderer(raster, REAR_CAMERA) if spec.rear_camera else None
    name = map_name or Path(spec.map_path).name.replace(".net.xml", "")
    scene_id = f"{name}-{spec.seed}"
    recorded_on = maps.map_id(spec.map_path)  # the map file the samples are scored against
    by_step = {fr.step: fr for fr in frames}
    spans = smp.maneuver_spans(plan, rn)
    expert = ExpertDriver(plan, ExpertParams(), STEP_S)  # poses of recovery paths
    rec_rng = random.Random(f"recovery-{spec.seed}")
    per = STEPS_PER_FRAME
    samples = []
    for k in sample_steps(spec, plan, rn, log, frames):
        fr = by_step[k]
        pose = log.pose[k].copy()
        hist = log[[k - (HISTORY_FRAMES - 1 - j) * per for j in range(HISTORY_FRAMES)]]
        fut = log[[k + (j + 1) * per for j in range(FUTURE_POSES)]]
        objs = fr.objects
        obj_future = object_futures(
            objs, [by_step[k + (j + 1) * per].objects for j in range(FUTURE_POSES)])
        s, v = float(log.s[k]), float(log.speed[k])
        future_ax = log.accel[k:k + FUTURE_POSES * per + 1, 0]
        tags = sample_tags(plan, rn, s, fr, future_ax, bool(log.emergency[k:k + 40].any()),
                           objs, pose, v)
        tag, nxt, _ = smp.next_maneuver(spans, s, float(log.s[k + FUTURE_POSES * per]))
        common = {"scene_id": scene_id, "map_name": name, "t": float(fr.t),
                  "ego_state": log.motion[k], "yaw_rate": float(log.yaw_rate[k]),
                  "route_xy": plan.xy,
                  "maneuvers": plan.maneuvers, "objects": objs, "objects_future": obj_future,
                  "traffic_lights": fr.lights, "route_s": s, "maneuver_tag": tag,
                  "map_id": recorded_on, "speed_limit_mps": route_speed_limit_mps(plan, s),
                  "next_maneuver": None if nxt is None else nxt.row,
                  "next_maneuver_distance_m": math.nan if nxt is None else nxt.start_s - s}
        views = _Views(spec, rn, plan, front, narrow, rear, objs, fr.lights, hist.motion)
        samples.append(views.sample(common, pose, hist.pose, fut.pose, tags, None))
        cfg = spec.sampling
        if (cfg is None or cfg.recovery_fraction <= 0.0
                or rec_rng.random() >= cfg.recovery_fraction):
            continue
        rec = _recovery(expert, log, k, rec_rng, cfg, rn, objs, obj_future)
        if rec is not None:
            r_pose, r_hist, r_fut, offset = rec
            samples.append(views.sample(common, r_pose, r_hist, r_fut, tags + ["recovery"],
                                        offset))
    return samples


@dataclass
class _Views:
    """What a sample of one step sees from a pose: cameras, local map, command."""
    spec: SceneSpec
    rn: RoadNetwork
    plan: RoutePlan
    front: CameraRenderer
    narrow: CameraRenderer | None
    rear: CameraRenderer | None
    objects: np.ndarray
    lights: np.ndarray
    hist_motion: np.ndarray  # (H, 4) vx, vy, ax, ay of the history rows

    def sample(self, common: dict, pose: np.ndarray, hist_world: np.ndarray,
               fut_world: np.ndarray, tags: list[str], offset: np.ndarray | None) -> Sample:
        spec, rn, objs = self.spec, self.rn, self.objects
        hist = np.concatenate([world_to_ego(hist_world, pose), self.hist_motion], 1)
        lanes = rn.lanes_near(pose[0], pose[1], LOCAL_RADIUS_M)
        narrow = self.narrow
        return Sample(
            **common, image_front=encode_jpeg(self.front.render(pose, objs, self.lights)),
            camera_front=spec.camera.K, camera_front_extrinsics=spec.camera.extrinsics,
            ego_pose=pose, ego_history=hist,
            command=route_command(self.plan, pose, common["route_s"]),
            future=world_to_ego(fut_world, pose),
            drivable_area=rn.local_drivable(pose[0], pose[1], LOCAL_RADIUS_M),
            lanes=[g.shape for g in lanes], lane_ids=[g.lane_id for g in lanes], tags=tags,
            image_rear=encode_jpeg(self.rear.render(pose, objs, None)) if self.rear else None,
            image_front_narrow=(encode_jpeg(narrow.render(pose, objs, self.lights))
                                if narrow else None),
            camera_front_narrow=spec.narrow_camera.K if narrow else None,
            camera_front_narrow_extrinsics=spec.narrow_camera.extrinsics if narrow else None,
            recovery_offset=offset)


def _recovery(expert: ExpertDriver, log: EgoLog, k: int, rng: random.Random,
              cfg: smp.Sampling, rn: RoadNetwork, objs: np.ndarray, obj_future: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """A recovery variant of step k: (displaced pose, history poses, future poses (world),
    (lateral, heading) displacement), or None (too slow, or no comfortable, clear way back
    after RECOVERY_TRIES ever smaller displacements)."""
    per = STEPS_PER_FRAME
    horizon = FUTURE_POSES * per
    s_steps, v_steps = log.s[k:k + horizon + 1], log.speed[k:k + horizon + 1]
    d_draw, psi_draw = smp.draw_displacement(rng, cfg)
    if not smp.can_recover(float(v_steps[0]), float(s_steps[-1] - s_steps[0])):
        return None
    hist_s = log.s[[k - (HISTORY_FRAMES - 1 - j) * per for j in range(HISTORY_FRAMES)]]
    for attempt in range(smp.RECOVERY_TRIES):
        d0, psi0 = d_draw * 0.5 ** attempt, psi_draw * 0.5 ** attempt
        rec = smp.recovery_for(expert, s_steps, v_steps, d0, psi0)
        if rec is None:
            continue
        poses = expert.poses(s_steps[::per], shift=rec)
        if not smp.recovery_clear(poses, rn.local_drivable(poses[0, 0], poses[0, 1], 30.0),
                                  objs, obj_future):
            continue
        drift = smp.history_shift(float(hist_s[0]), float(hist_s[-1]), d0, psi0)
        hist = expert.poses(hist_s, shift=drift)
        hist[-1] = poses[0]
        return poses[0], hist, poses[1:], np.array([d0, psi0])
    return None
