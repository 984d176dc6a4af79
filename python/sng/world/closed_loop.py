"""Closed-loop world: a planner drives the ego through SUMO traffic, one 0.1 s step at a time.

    world = ClosedLoopWorld(SceneSpec(map_path, seed=3))
    state = world.reset()
    expert = world.expert_planner()
    while not state.done:
        result = world.step(expert.plan(state))   # (8, 3) ego-frame poses at 0.5..4 s
        state = result.state

``step`` moves the ego along the trajectory for one step with the world's ego motion model
(``sng.ego_motion.EgoMotion``; by default the PDM score's own C++ tracker,
``sng.eval.simulation.TrackerEgo``: the ego drives a plan as the scorer simulates it), moves the
ego in SUMO, advances the traffic, and reports
collisions, leaving the drivable area, running a red light and route progress. Same spec (seed),
same planner -> same result.

A ``WorldState`` is the world's own state after a step, SUMO's internals included (object lane
ids and signals, light states per stop line, the true arc length). Planners never see it: the
evaluation's runner (``sng.eval.closed_loop``) turns it into the planner-visible
``sng.eval.planners.Observation``; only the world's expert (``ExpertPlanner``) reads it.

The route the world gives the ego continues past the goal by a run-out (at least
``routing.RUNOUT_M``, longer where the expert would otherwise start braking for the run-out's end
before the goal: ``runout_length_m``; the straightest way on through the network; shorter or
none at a dead end): the route is
completed when its end is reached (``goal_s``), as on CARLA/Bench2Drive routes, and a planner
that reads the end of its route as a stop does not brake for the goal.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

import numpy as np

from sng.ego_motion import EgoMotion
from sng.eval.simulation import TrackerEgo
from sng.geometry import world_to_ego
from sng.sample import FUTURE_DT_S, FUTURE_POSES
from sng.world import checks
from sng.world.expert import Environment, ExpertDriver, ExpertParams, ExpertState, Recovery
from sng.world.render import CameraRenderer
from sng.world.routing import (
    RUNOUT_M,
    RoutePlan,
    extend_route,
    plan_route,
    random_route,
    route_side_lanes,
)
from sng.world.sampling import RECOVERY_MIN_LENGTH_M, RECOVERY_MIN_SPEED_MPS, recovery_for
from sng.world.scenarios import EmergencyBrake, Overtaking, make_scenario
from sng.world.scene import LOCAL_RADIUS_M, OBJECT_RADIUS_M, SceneSpec, WorldCache, start_speed
from sng.world.sim import STEP_S, TrafficSim

# [m] the route is completed once the ego's front bumper is this close to the route's end (the
# expert stops with its front 2 m before the end of the route it drives; a goal at the very end
# is never reached when the run-out past the goal is missing: dead end)
GOAL_MARGIN_M = 3.0
SCENARIO_ROUTE_TRIES = 40  # random routes tried for one that offers the scenario's site
RUNOUT_SPEED_WINDOW_M = 200.0  # [m] the run-out covers the braking from the fastest lane speed
                               # limit over this last stretch of the route (runout_length_m)
# [m] half-size of the square whose drivable-area parts an observation holds: a 4 s plan at
# 30 m/s (the dataset's 60 m, LOCAL_RADIUS_M, cut off a highway plan at 21 m/s, 79 m long, whose
# replan then failed DAC: with the run-out the expert drives through its goal at highway speed)
DRIVABLE_RADIUS_M = 120.0
# [m] half-size of the square whose drivable parts the off-road check unites: every part that
# can touch the ego box (3.7 m ahead of the rear axle, 0.9 m behind, 0.93 m to a side) reaches
# into it, so the check is the same as on the whole area, and cheaper than on the observation's
OFF_ROAD_RADIUS_M = 10.0


@dataclass
class WorldState:
    t: float                      # [s] simulation time
    ego_state: dict[str, float]   # as ego_state_t: x, y, yaw, vx, vy, ax, ay, yaw_rate
    ego_pose: np.ndarray          # (3,) world x, y, yaw of the rear axle
    route_xy: np.ndarray          # (P, 2) world centerline
    maneuvers: np.ndarray         # (K, 4) s, action, hint, exit (sample.MAN_* columns)
    route_s: float                # [m] ego arc length on the route (world truth)
    objects: np.ndarray           # (O, 10) sample.OBJ_* rows within 80 m
    object_lanes: list[str]       # SUMO lane id of each object
    image_front: np.ndarray | None  # RGB (H, W, 3) uint8, when render=True
    drivable_area: list[np.ndarray]  # local polygons (Q, 2)
    lanes: list[np.ndarray]
    lane_ids: list[str]
    traffic_lights: np.ndarray    # (n, 3) stop line x, y, state (0 red, 1 yellow, 2 green)
    route_lights: dict[int, str]  # stop-line index on the route -> 'r' / 'y' / 'g'
    done: bool                    # route completed or time is up
    # SUMO signal bits of each object (bit 0 right blinker: leaving a roundabout at its next exit)
    object_signals: list[int] = field(default_factory=list)
    # RGB of SceneSpec.narrow_camera (camera.FRONT_NARROW_CAMERA; over LCM the channel
    # camera.CHANNEL_FRONT_NARROW, sng.image_t), when render=True and the spec names one
    image_front_narrow: np.ndarray | None = None
    # (K, 4) [s0, s1, left_offset_m, right_offset_m]: the same-direction lanes beside the route
    # (routing.route_side_lanes; route_lanes_t), a lane-level map's knowledge of the route
    route_lanes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))


@dataclass
class StepResult:
    state: WorldState
    collisions: list[int] = field(default_factory=list)  # object ids overlapping the ego
    off_road: bool = False          # an ego box corner outside the drivable area
    red_light: bool = False         # the ego's front crossed a red stop line this step
    progress_m: float = 0.0         # [m] route arc length gained this step
    invalid_trajectory: bool = False  # NaN / wrong shape: the ego braked instead


def runout_length_m(plan: RoutePlan, params: ExpertParams, min_m: float = RUNOUT_M) -> float:
    """[m] run-out wanted past ``plan``'s end: at least ``min_m``, and enough that the expert,
    which starts braking for the end of the route it drives once that needs ``brake_onset``
    (v^2 / (2 b) before it), does not brake before the goal at the fastest speed it drives over
    the route's last RUNOUT_SPEED_WINDOW_M (lane limit x ``speed_factor``: 145 m at 13.9 m/s,
    470 m at 25 m/s). 0 stays 0 (no run-out)."""
    if not math.isfinite(min_m) or min_m < 0:
        raise ValueError(f"runout_length_m: min_m must be finite and >= 0, got {min_m}")
    if min_m == 0.0:
        return 0.0
    last = plan.s >= plan.length - RUNOUT_SPEED_WINDOW_M
    v = float(np.max(plan.speed_limit[last])) * params.speed_factor
    return max(min_m, v * v / (2.0 * params.brake_onset))


class ClosedLoopWorld:
    """``plan`` is the route the ego is given (route + run-out: observations, the expert, SUMO's
    ego route); ``route`` the same plan cut at the route's last edge (what the route offers:
    scenario sites, families); ``route_end_s`` the route's end on ``plan``. ``runout_m`` [m]:
    the run-out wanted past the goal (0: the route ends at the goal, as before the run-out).
    ``ego_motion``: how the ego follows a plan (default TrackerEgo(), the scorer's tracker)."""

    def __init__(self, spec: SceneSpec, cache: WorldCache | None = None, render: bool = True,
                 runout_m: float = RUNOUT_M, ego_motion: EgoMotion | None = None):
        if not math.isfinite(runout_m) or runout_m < 0:
            raise ValueError(f"ClosedLoopWorld: runout_m must be finite and >= 0, got {runout_m}")
        self.spec = spec
        self.cache = cache or WorldCache()
        self.rn = self.cache.net(spec.map_path)
        self.render = render
        self.runout_m = runout_m
        self.ego_motion = ego_motion if ego_motion is not None else TrackerEgo()
        self.params = ExpertParams()
        self.sim: TrafficSim | None = None
        self.plan: RoutePlan | None = None
        self.route_lanes = np.zeros((0, 4))  # route_side_lanes of the plan (reset)
        self.route: RoutePlan | None = None
        self.route_end_s = math.nan

    # ---- life cycle ---------------------------------------------------------------------------
    def reset(self) -> WorldState:
        self.close()
        self.s = 5.0
        self.scenario = make_scenario(self.spec.scenario) if self.spec.scenario else None
        site = None
        rng = random.Random(f"scene-{self.spec.seed}")
        for _ in range(SCENARIO_ROUTE_TRIES):
            if self.spec.route_edges:
                base = plan_route(self.rn, list(self.spec.route_edges))
            else:
                base = random_route(self.rn, rng, self.spec.min_route_m, self.spec.max_route_m)
            if (self.scenario is not None and not self.spec.route_edges
                    and self.scenario.find_site(base, self.rn, self.s) is None):
                continue  # no site on this route (checked before the costlier run-out)
            ext = extend_route(self.rn, base, runout_length_m(base, self.params, self.runout_m))
            self.plan, self.route, self.route_end_s = ext.plan, ext.route, ext.end_s
            self.route_lanes = route_side_lanes(self.plan, self.rn)
            if self.scenario is None:
                break
            # the event's site lies on the route, not on the run-out past its goal (arc lengths
            # of the extended plan)
            site = self.scenario.find_site(self.route, self.rn, self.s)
            if site is not None or self.spec.route_edges:
                break
        if self.scenario is not None and site is None:
            raise ValueError(f"scenario {self.spec.scenario!r}: no route on {self.spec.map_path} "
                             f"(seed {self.spec.seed}) offers a site for it")
        self._expert = ExpertDriver(self.plan, self.params, STEP_S, net=self.rn)
        geo = self._expert.geo
        self.v = start_speed(self._expert, self.s)
        self.a = 0.0
        self.yaw_rate = 0.0
        self.ego_motion.reset(self.v)
        x, y, yaw = geo.pose(self.s)
        self.pose = np.array([x, y, yaw])
        p = self.params
        self.sim = TrafficSim(self.rn, self.spec.seed, self.spec.vehicles, p.ego_length,
                              p.ego_width, p.rear_overhang)
        self.sim.start()
        self.sim.add_ego(self.plan.edges, x, y, yaw, self.v)
        self.sim.clear_around(x, y, 40.0)
        if isinstance(self.scenario, Overtaking):
            self.scenario.stage(self.sim, site)
        elif isinstance(self.scenario, EmergencyBrake):
            self.scenario.stage(self.sim, site, self.plan, self.v)
        self._camera = (CameraRenderer(self.cache.raster(self.spec.map_path), self.spec.camera)
                        if self.render else None)
        self._narrow = (CameraRenderer(self.cache.raster(self.spec.map_path),
                                       self.spec.narrow_camera)
                        if self.render and self.spec.narrow_camera is not None else None)
        self._state = self._observe()
        return self._state

    def close(self) -> None:
        if self.sim is not None:
            self.sim.close()
            self.sim = None

    def __enter__(self) -> ClosedLoopWorld:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def goal_s(self) -> float:
        """[m] rear-axle arc length on ``plan`` at which the route counts as completed: the
        front bumper GOAL_MARGIN_M before the route's end (not the run-out's)."""
        if self.plan is None:
            raise RuntimeError("ClosedLoopWorld: call reset() first")
        p = self.params
        return max(self.route_end_s - GOAL_MARGIN_M - (p.ego_length - p.rear_overhang), 0.0)

    # ---- state --------------------------------------------------------------------------------
    def observe(self) -> WorldState:
        if self.sim is None:
            raise RuntimeError("ClosedLoopWorld: call reset() first")
        return self._state

    def _observe(self) -> WorldState:
        sim, plan = self.sim, self.plan
        x, y = float(self.pose[0]), float(self.pose[1])
        objs = sim.objects()
        obj_lanes, obj_signals = sim.object_lanes, sim.object_signals
        if len(objs):
            near = np.hypot(objs[:, 0] - x, objs[:, 1] - y) < OBJECT_RADIUS_M
            objs = objs[near]
            obj_lanes = [ln for ln, keep in zip(obj_lanes, near) if keep]
            obj_signals = [sg for sg, keep in zip(obj_signals, near) if keep]
        lights = sim.traffic_lights_near(x, y, LOCAL_RADIUS_M)
        route_lights = {i: sim.link_state(tls, link)
                        for i, (sl, tls, link) in enumerate(plan.stop_lines)
                        if -10.0 < sl - self.s < 150.0}
        lanes = self.rn.lanes_near(x, y, LOCAL_RADIUS_M)
        state = {"x": x, "y": y, "yaw": float(self.pose[2]), "vx": self.v, "vy": 0.0,
                 "ax": self.a, "ay": self.v * self.yaw_rate, "yaw_rate": self.yaw_rate}
        done = self.s >= self.goal_s or sim.time >= self.spec.max_duration_s
        return WorldState(
            t=sim.time, ego_state=state, ego_pose=self.pose.copy(), route_xy=plan.xy,
            maneuvers=plan.maneuvers, route_s=self.s, objects=objs, object_lanes=obj_lanes,
            image_front=self._camera.render(self.pose, objs, lights) if self._camera else None,
            drivable_area=self.rn.local_drivable(x, y, DRIVABLE_RADIUS_M),
            lanes=[g.shape for g in lanes], lane_ids=[g.lane_id for g in lanes],
            traffic_lights=lights, route_lights=route_lights, done=done,
            object_signals=obj_signals,
            image_front_narrow=(self._narrow.render(self.pose, objs, lights) if self._narrow
                                else None),
            route_lanes=self.route_lanes)

    # ---- stepping -----------------------------------------------------------------------------
    def step(self, trajectory: np.ndarray) -> StepResult:
        if self.sim is None:
            raise RuntimeError("ClosedLoopWorld: call reset() first")
        traj = np.asarray(trajectory, dtype=np.float64)
        invalid = traj.shape != (FUTURE_POSES, 3) or not np.all(np.isfinite(traj))
        moved = self.ego_motion.step(self.pose, self.v, None if invalid else traj, STEP_S)
        v_mid = (self.v + moved.speed_mps) / 2
        x, y, yaw = (float(c) for c in moved.pose)
        v = moved.speed_mps
        self.a, self.v, self.yaw_rate = moved.accel_mps2, v, moved.yaw_rate_rps
        self.pose = np.array([x, y, yaw])
        s_prev = self.s
        geo = self._expert.geo
        s_near, _ = geo.locate(x, y, self.s - 2.0, self.s + v_mid * STEP_S + 5.0)
        self.s = max(s_near, self.s)
        # red light: the front crossed a red stop line this step
        front_prev = s_prev + self.params.ego_length - self.params.rear_overhang
        front = self.s + self.params.ego_length - self.params.rear_overhang
        red = any(front_prev < sl <= front and self._state.route_lights.get(i, "g") == "r"
                  for i, (sl, _, _) in enumerate(self.plan.stop_lines))
        self.sim.place_ego(x, y, yaw, v)
        if self.scenario is not None:
            front_s = self.s + self.params.ego_length - self.params.rear_overhang
            self.scenario.step(self.sim, self.sim.time, front_s, self._project_point)
        self.sim.step()
        self._state = self._observe()
        return StepResult(
            state=self._state, collisions=checks.ego_collides(self.pose, self._state.objects),
            off_road=checks.ego_off_road(
                self.pose, self.rn.local_drivable(x, y, OFF_ROAD_RADIUS_M)),
            red_light=red, progress_m=self.s - s_prev, invalid_trajectory=invalid)

    def _project_point(self, x: float, y: float) -> tuple[float, float]:
        """(route arc length, distance to the route) of a world point near the ego."""
        s, d = self._expert.geo.project(np.array([[x, y]]), self.s - 20.0, self.s + 120.0)
        return float(s[0]), float(d[0])

    # ---- the expert as a planner ---------------------------------------------------------------
    def expert_planner(self) -> ExpertPlanner:
        if self.plan is None:
            raise RuntimeError("ClosedLoopWorld: call reset() first")
        return ExpertPlanner(self._expert)


class ExpertPlanner:
    """The dataset's expert as a closed-loop planner: rolls itself out 4 s, objects at constant
    velocity and lights unchanged, and returns the 8 poses at 0.5 s in the ego frame."""

    def __init__(self, expert: ExpertDriver):
        self.expert = expert
        # time standing at a busy roundabout entry, carried from plan to plan (the expert grows
        # patient with it, as it does when it drives the dataset's scenes step by step)
        self._ring_wait_s = 0.0
        self._waiting_since: float | None = None

    def plan(self, obs: WorldState) -> np.ndarray:
        return self.label(obs).plan

    def label(self, obs: WorldState, recover: bool = False) -> ExpertLabel:
        """The expert's 4 s plan from ``obs`` and the 10 Hz states of its rollout. With
        ``recover``, an ego away from the expert's lateral line (the centerline, or a pass's
        offset) by more than RECOVER_MIN_* gets the expert's way back (``sampling.recovery_for``:
        the minimum-jerk return within the recovery comfort bounds at the rollout's speeds)
        instead of a plan that starts on that line; where there is none (in a tight curve the
        route alone is near the bounds) the plan starts on the line if the ego is within
        SNAP_MAX_* of it, and else ``recovered`` is False (no label: too far off)."""
        if self._waiting_since is not None:
            self._ring_wait_s += obs.t - self._waiting_since
        st = ExpertState(s=obs.route_s, v=obs.ego_state["vx"], a=obs.ego_state["ax"],
                         ring_wait_s=self._ring_wait_s)
        env = Environment(obs.objects, obs.route_lights, obs.object_lanes,
                          obs.object_signals or None)
        self.expert.update_shift(st, env, obs.t)
        states = self.expert.rollout(st, env, FUTURE_POSES * FUTURE_DT_S)
        if states[0].ring_wait_s > 0.0:
            self._waiting_since = obs.t
        else:
            self._ring_wait_s, self._waiting_since = 0.0, None
        per = int(round(FUTURE_DT_S / self.expert.dt))
        s_knots = np.array([s.s for s in states[per - 1::per]])
        shift, recovered, offset = None, True, None
        if recover and self.expert.shift is None:
            d0, psi0 = lateral_error(self.expert.pose(obs.route_s), obs.ego_pose)
            if abs(d0) > RECOVER_MIN_LATERAL_M or abs(psi0) > RECOVER_MIN_HEADING_RAD:
                s_steps = np.array([st.s] + [s.s for s in states])
                v_steps = np.array([st.v] + [s.v for s in states])
                shift = (recovery_for(self.expert, s_steps, v_steps, d0, psi0,
                                      LABEL_MAX_EXTRA_CURVATURE)
                         if st.v >= RECOVERY_MIN_SPEED_MPS else slow_recovery(st.s, d0, psi0))
                offset = np.array([d0, psi0]) if shift is not None else None
                recovered = shift is not None or (abs(d0) <= SNAP_MAX_LATERAL_M
                                                  and abs(psi0) <= SNAP_MAX_HEADING_RAD)
        poses = (self.expert.poses(s_knots, shift=shift) if shift is not None
                 else np.array([[*self.expert.pose(s)] for s in s_knots]))
        return ExpertLabel(world_to_ego(poses, np.asarray(obs.ego_pose, float)), states,
                           recovered, offset)


# [m], [rad] an ego this close to the expert's line (lateral, heading) is on it: no way back
# (the tracker's own error in a curve is of this size)
RECOVER_MIN_LATERAL_M = 0.2
RECOVER_MIN_HEADING_RAD = 0.05
# [m], [rad] without a comfortable way back, a plan that starts on the line is the label of an
# ego at most this far from it (about the tracker's error in the sharpest curves)
SNAP_MAX_LATERAL_M = 0.75
SNAP_MAX_HEADING_RAD = 0.15
# [1/m] curvature a way back may add to the route's: the recovery samples' bound (0.05) is for
# displacements drawn at will; an ego that turned in late or early is often 0.15-0.25 rad off
# in a junction, and the PDM tracker follows up to 0.2 1/m
LABEL_MAX_EXTRA_CURVATURE = 0.15


def slow_recovery(s0: float, d0: float, psi0: float) -> Recovery | None:
    """The way back of an ego slower than RECOVERY_MIN_SPEED_MPS: the shortest Recovery (from
    RECOVERY_MIN_LENGTH_M, x 1.25 a try, up to 4 x) whose own curvature stays within
    LABEL_MAX_EXTRA_CURVATURE (at walking pace yaw rate and lateral acceleration are no bound;
    the 4 s rollout covers too little of the way for sampling.recovery_comfortable's check)."""
    length = RECOVERY_MIN_LENGTH_M
    while length <= 4.0 * RECOVERY_MIN_LENGTH_M:
        rec = Recovery(s0, length, d0, psi0)
        s = np.linspace(s0, s0 + length, 201)
        _, slope = rec.offsets(s)
        if np.max(np.abs(np.gradient(np.arctan(slope), s))) <= LABEL_MAX_EXTRA_CURVATURE:
            return rec
        length *= 1.25
    return None


@dataclass
class ExpertLabel:
    plan: np.ndarray               # (8, 3) ego-frame poses at 0.5..4 s
    states: list[ExpertState]      # the rollout, every expert.dt (10 Hz)
    recovered: bool = True         # False: the ego is off the expert's line and no
                                   # comfortable way back was found (ExpertPlanner.label)
    # (lateral [m], heading [rad]) of the ego from the expert's line when the plan is a way
    # back to it (Sample.recovery_offset), else None
    recovery_offset: np.ndarray | None = None


def lateral_error(line_pose: tuple[float, float, float], ego_pose: np.ndarray
                  ) -> tuple[float, float]:
    """(lateral [m], left > 0; heading [rad], ccw > 0) of ``ego_pose`` (x, y, yaw) from the
    line's pose at the same arc length."""
    x, y, yaw = line_pose
    dx, dy = float(ego_pose[0]) - x, float(ego_pose[1]) - y
    d = -dx * math.sin(yaw) + dy * math.cos(yaw)
    psi = math.atan2(math.sin(float(ego_pose[2]) - yaw), math.cos(float(ego_pose[2]) - yaw))
    return d, psi
