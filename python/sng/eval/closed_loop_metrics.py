"""Closed-loop metrics (Bench2Drive-style, docs/definitions.md): what one route scores and the
suite's aggregates, apart from the runner that drives the routes (``sng.eval.closed_loop``).

The runner feeds every 0.1 s step of a route into a ``RouteTally`` (the ego's pose and speed,
the objects it sees, the world's contact / red-light / off-road events) and asks it for the
``RouteResult``; ``aggregate_closed_loop`` turns the results of a suite into Driving Score,
Success Rate, Efficiency, Comfortness and Multi-Ability per scenario family. The tally reads only
planner-visible data (``sng.eval.scene.Scene``), never the world's internals.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from sng.comfort import ComfortBounds, driven_signals, within_bounds
from sng.enums import Action, Hint, ObjectClass
from sng.eval import metrics
from sng.eval.config import PdmConfig
from sng.eval.pdm import SceneContext
from sng.eval.scene import Scene
from sng.eval.simulation import center_boxes
from sng.sample import OBJ_CLASS, OBJ_ID, OBJ_VX, OBJ_VY

# Bench2Drive infraction penalties (multiplicative), docs/definitions.md section 5
PENALTY = {"collision_pedestrian": 0.5, "collision_vehicle": 0.6, "collision_static": 0.65,
           "red_light": 0.7, "stop_sign": 0.8, "scenario_timeout": 0.7,
           "yield_emergency_vehicle": 0.7}
FAMILIES = ("merging", "overtaking", "emergency_brake", "give_way", "traffic_signs")
COMPLETION_DONE = 0.99        # route completion counted as finished
COMFORT_SEGMENT_FRAMES = 20   # Bench2Drive: share of 20-frame segments within the bounds
EFFICIENCY_RADIUS_M = 50.0    # vehicles this close count as surrounding traffic
EFFICIENCY_MIN_TRAFFIC_MPS = 0.5  # steps whose surrounding traffic is slower are skipped


@dataclass
class RouteResult:
    name: str
    planner: str
    route_length_m: float
    completion: float                       # [0, 1]
    penalty: float                          # product of infraction penalties
    driving_score: float                    # completion x penalty, [0, 1]
    success: bool
    infractions: dict[str, int]
    families: list[str]
    efficiency: float | None                # ego speed / surrounding traffic speed (mean)
    comfortness: float | None               # share of comfortable 20-frame segments
    sim_time_s: float
    world_wall_s: float                     # wall time in the world (planner excluded)
    planner_wall_s: float
    collisions_not_at_fault: int = 0        # contacts NAVSIM's rules do not blame on the ego
    scenario_happened: bool | None = None   # staged event took place (None: no staged event)
    pdm: dict[str, float] | None = None     # mean PDM sub-metrics of the replans (replans.py)
    plans_scored: int = 0                   # replans in `pdm`
    # who drove the planner's plans on this route (planners with route_stats(), the node:
    # model / guard / brake / none, and replans it skipped), None for the others
    planner_stats: dict[str, int] | None = None
    # the node's plans its model did not drive, per kind of reason (route_reasons())
    planner_reasons: dict[str, int] | None = None
    trajectory: list[list[float]] = field(default_factory=list)  # world x, y, yaw at 10 Hz

    def as_dict(self) -> dict:
        return asdict(self)


def route_families(plan, scenario: str | None = None) -> list[str]:
    """Scenario families a route exercises: from the route plan (fixed per route) and the
    event staged on it. A lane change the route needs (to reach a turn lane) is merging into the
    next lane's traffic; overtaking and emergency brake are staged events only."""
    fam = []
    if (getattr(plan, "merges", None) or getattr(plan, "lane_changes", None)
            or any(int(m[2]) in (Hint.ENTER_HIGHWAY, Hint.MERGE, Hint.ENTER_RAMP)
                   for m in plan.maneuvers)):
        fam.append("merging")
    if scenario in ("overtaking", "emergency_brake"):
        fam.append(scenario)
    if getattr(plan, "stop_lines", None):
        fam.append("traffic_signs")
    # Turning left or entering a roundabout at a junction means yielding to oncoming traffic.
    if any(int(m[1]) in (Action.TURN_LEFT, Action.U_TURN, Action.ENTER_ROUNDABOUT)
           for m in plan.maneuvers):
        fam.append("give_way")
    return fam


def collision_at_fault(scene: Scene, obj_row: np.ndarray, config: PdmConfig) -> bool:
    """NAVSIM's at-fault rules (sng.eval.metrics) applied to one closed-loop contact of the ego of
    ``scene`` with the object ``obj_row`` (a row of Sample.objects)."""
    ego_box = center_boxes(np.asarray(scene.ego_pose, float), config.ego)
    obj_box = np.array([*obj_row[:3], obj_row[3], obj_row[4]], float)
    kind = metrics.collision_type(ego_box, float(scene.ego_state[0]), obj_box,
                                  float(np.hypot(obj_row[OBJ_VX], obj_row[OBJ_VY])), config)
    if kind != metrics.ACTIVE_LATERAL:
        return metrics.is_at_fault(kind, False)
    areas = SceneContext(scene, config).areas(ego_box[None])
    return metrics.is_at_fault(kind, bool(areas.multiple_lanes_or_off_road()[0]))


def collision_key(obj_class: int) -> str:
    """The PENALTY key of a collision with an object of that class."""
    if obj_class == ObjectClass.PEDESTRIAN or obj_class == ObjectClass.BICYCLE:
        return "collision_pedestrian"
    if obj_class == ObjectClass.STATIC:
        return "collision_static"
    return "collision_vehicle"


def comfortness(xs: np.ndarray, ys: np.ndarray, yaws: np.ndarray, speeds: np.ndarray,
                dt_s: float, bounds: ComfortBounds, window: int) -> float | None:
    """Share of consecutive 20-frame segments whose filtered signals stay within the bounds."""
    n = len(xs) // COMFORT_SEGMENT_FRAMES
    if n == 0:
        return None
    k = n * COMFORT_SEGMENT_FRAMES
    seg = [a[:k].reshape(n, COMFORT_SEGMENT_FRAMES) for a in (xs, ys, yaws, speeds)]
    sig = driven_signals(*seg, dt_s=dt_s, window=window)
    return float(within_bounds(sig, bounds).mean())


def route_completion(s_start_m: float, s_end_m: float, goal_s_m: float,
                     off_road_progress_m: float) -> float:
    """[0, 1] share of the way from the start to the goal driven on the road."""
    done_m = s_end_m - s_start_m - off_road_progress_m
    return float(np.clip(done_m / max(goal_s_m - s_start_m, 1e-6), 0.0, 1.0))


@dataclass
class RouteTally:
    """What the runner saw on one route, step by step, and the route's metrics from it."""

    config: PdmConfig = field(default_factory=PdmConfig)
    step_s: float = 0.1                      # [s] time between two add_step calls
    infractions: dict[str, int] = field(default_factory=lambda: {k: 0 for k in PENALTY})
    collisions_not_at_fault: int = 0
    off_road_progress_m: float = 0.0         # [m] route progress made off the drivable area
    poses: list[tuple[float, float, float]] = field(default_factory=list)  # world x, y, yaw
    speeds_mps: list[float] = field(default_factory=list)
    efficiency: list[float] = field(default_factory=list)  # ego / surrounding traffic speed
    collided: set[int] = field(default_factory=set)        # object ids already counted

    def add_step(self, pose: np.ndarray, speed_mps: float, objects: np.ndarray,
                 collisions: list[int], red_light: bool, off_road: bool, progress_m: float,
                 contact_scene: Callable[[], Scene]) -> None:
        """One step's ego pose and speed after it, the objects around, and the world's events:
        ids of the objects overlapping the ego, a red stop line crossed, a corner off the road
        and the route progress [m]. ``contact_scene`` builds the public scene of the step (for
        the at-fault rules of a new contact; only called then)."""
        self.poses.append((pose[0], pose[1], pose[2]))
        self.speeds_mps.append(speed_mps)
        for oid in collisions:
            if oid in self.collided:
                continue
            self.collided.add(oid)
            rows = objects[objects[:, OBJ_ID] == oid] if len(objects) else []
            if len(rows) and not collision_at_fault(contact_scene(), rows[0], self.config):
                # SUMO's drivers do not always react to the externally moved ego: a car that
                # runs into a stopped ego or into its back is not the planner's infraction.
                self.collisions_not_at_fault += 1
                continue
            cls = int(rows[0][OBJ_CLASS]) if len(rows) else 1
            self.infractions[collision_key(cls)] += 1
        if red_light:
            self.infractions["red_light"] += 1
        if off_road:
            self.off_road_progress_m += progress_m
        if len(objects):
            d = np.hypot(objects[:, 0] - pose[0], objects[:, 1] - pose[1])
            near = (d < EFFICIENCY_RADIUS_M) & (objects[:, OBJ_CLASS] == ObjectClass.VEHICLE)
            if near.any():
                traffic = float(np.mean(np.hypot(objects[near, OBJ_VX], objects[near, OBJ_VY])))
                if traffic > EFFICIENCY_MIN_TRAFFIC_MPS:
                    self.efficiency.append(speed_mps / traffic)

    def result(self, name: str, planner: str, route_length_m: float, completion: float,
               families: list[str], sim_time_s: float, world_wall_s: float,
               planner_wall_s: float, **extra) -> RouteResult:
        """The route's result at ``completion`` (route_completion); an unfinished route counts a
        scenario timeout. ``extra``: RouteResult's optional fields (pdm, planner_stats, ...)."""
        if completion < COMPLETION_DONE:
            self.infractions["scenario_timeout"] += 1
        penalty = math.prod(PENALTY[k] ** n for k, n in self.infractions.items())
        success = completion >= COMPLETION_DONE and not any(self.infractions.values())
        xs, ys, yaws = (np.array([p[i] for p in self.poses]) for i in range(3))
        c = comfortness(xs, ys, yaws, np.array(self.speeds_mps), self.step_s,
                        self.config.comfort, self.config.comfort_filter_window)
        traj = [[round(float(a), 3), round(float(b), 3), round(float(y), 4)]
                for a, b, y in self.poses]
        return RouteResult(name, planner, route_length_m, completion, penalty,
                           completion * penalty, success, dict(self.infractions), families,
                           float(np.mean(self.efficiency)) if self.efficiency else None, c,
                           sim_time_s, world_wall_s, planner_wall_s,
                           collisions_not_at_fault=self.collisions_not_at_fault,
                           trajectory=traj, **extra)


def driver_shares(results: list[RouteResult]) -> dict | None:
    """Plans by who drove them over all routes (RouteResult.planner_stats): counts and the share
    of the node's cycles [%] the model, the guard and braking drove; None without stats."""
    stats = [r.planner_stats for r in results if r.planner_stats is not None]
    if not stats:
        return None
    counts = {k: sum(s.get(k, 0) for s in stats) for k in sorted({k for s in stats for k in s})}
    cycles = sum(v for k, v in counts.items() if k != "skipped")
    share = {f"{k}_share": (100.0 * counts.get(k, 0) / cycles if cycles else None)
             for k in ("model", "guard", "brake", "none")}
    return {"counts": counts, "cycles": cycles, **share}


def reason_counts(results: list[RouteResult]) -> dict[str, int] | None:
    """The node's plans its model did not drive, per kind of reason over all routes (most
    frequent first); None without RouteResult.planner_reasons."""
    per = [r.planner_reasons for r in results if r.planner_reasons is not None]
    if not per:
        return None
    total: dict[str, int] = {}
    for counts in per:
        for k, n in counts.items():
            total[k] = total.get(k, 0) + n
    return dict(sorted(total.items(), key=lambda kv: (-kv[1], kv[0])))


def aggregate_closed_loop(results: list[RouteResult], num_routes: int) -> dict:
    """Driving Score (missing routes count 0), Success Rate, Efficiency, Comfortness [%] and
    Multi-Ability per family [%] (success rate over the routes of that family)."""
    ds = 100.0 * sum(r.driving_score for r in results) / max(num_routes, 1)
    sr = 100.0 * sum(r.success for r in results) / max(num_routes, 1)
    eff = [r.efficiency for r in results if r.efficiency is not None]
    com = [r.comfortness for r in results if r.comfortness is not None]
    multi = {}
    for fam in FAMILIES:
        rs = [r for r in results if fam in r.families]
        multi[fam] = {"n": len(rs), "success_rate": (100.0 * float(np.mean([r.success for r in rs]))
                                                     if rs else None)}
    present = [v["success_rate"] for v in multi.values() if v["success_rate"] is not None]
    # PDM score over every scored replan of every route (NAVSIM averages over scenes)
    scored = [r for r in results if r.pdm is not None and r.plans_scored > 0]
    n_plans = sum(r.plans_scored for r in scored)
    pdm = ({k: 100.0 * sum(r.pdm[k] * r.plans_scored for r in scored) / n_plans
            for k in scored[0].pdm} if n_plans else None)
    sim = sum(r.sim_time_s for r in results)
    world = sum(r.world_wall_s for r in results)
    return {
        "routes": num_routes, "completed_runs": len(results),
        "driving_score": ds, "success_rate": sr,
        "efficiency": 100.0 * float(np.mean(eff)) if eff else None,
        "comfortness": 100.0 * float(np.mean(com)) if com else None,
        "route_completion": 100.0 * float(np.mean([r.completion for r in results]))
        if results else 0.0,
        "multi_ability": multi,
        "multi_ability_mean": float(np.mean(present)) if present else None,
        "pdms": pdm["pdms"] if pdm else None, "pdm": pdm, "plans_scored": n_plans,
        "infractions": {k: sum(r.infractions[k] for r in results) for k in PENALTY},
        "collisions_not_at_fault": sum(r.collisions_not_at_fault for r in results),
        "sim_time_s": sim, "world_wall_s": world,
        "realtime_factor": sim / world if world > 0 else None,
        "planner_wall_s": sum(r.planner_wall_s for r in results),
        "drivers": (drivers := driver_shares(results)),
        "guard_share": drivers["guard_share"] if drivers else None,
        "planner_reasons": reason_counts(results),
        "brake_share": drivers["brake_share"] if drivers else None,
    }


CLOSED_LOOP_COLUMNS = [("driving_score", "DS", 1), ("success_rate", "SR", 1),
                       ("route_completion", "RC", 1), ("efficiency", "Efficiency", 1),
                       ("comfortness", "Comfortness", 1), ("multi_ability_mean", "Multi-Ab.", 1),
                       ("pdms", "PDMS (replans)", 1),
                       ("guard_share", "guard drove %", 1), ("brake_share", "braked %", 1)]
