"""NAVSIM v1.1 PDM score of ego-frame plans against a scene (docs/definitions.md, section 3).

    scorer = PdmScorer()
    result = scorer.score(scene, plans)          # plans (B, 8, 3) or (8, 3), ego frame
    result.pdms[0], result.row(0)                # per plan: nc, dac, ttc, c, ep, pdms, ...

EP compares each plan with a reference planner's raw progress (PDM-Closed-style,
sng.eval.reference), as NAVSIM scores each agent plan with the PDM-Closed plan only: pass
`reference_progress_m`, or use `ReferencePlanner.score_with_reference`, which runs the reference
(cached per scene id). Without a reference (None), EP is normalised over the plans of the call,
as PDM-Closed scores its own proposals. Rules: NAVSIM's PDMScorer (pdm_scorer.py), see
sng.eval.metrics and cpp/pdm/collision_metrics.h.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from sng import _pdm
from sng.comfort import navsim_signals, within_bounds
from sng.enums import ObjectClass
from sng.eval import metrics
from sng.eval.config import PdmConfig
from sng.eval.route import RouteProgress
from sng.eval.scene import Scene
from sng.eval.simulation import (
    SimulatedStates,
    center_boxes,
    check_plans,
    initial_actuators,
    simulate_plans,
)
from sng.geometry import ego_to_world

MAX_CONTEXTS = 1024  # scene contexts a scorer keeps between calls (~50-100 kB each)


class SceneContext:
    """Everything about a scene the scorer reuses across plans: the C++ scene geometry (drivable
    area, lanes) and collision scorer (object boxes over the 40 steps), route."""

    def __init__(self, scene: Scene, config: PdmConfig) -> None:
        self.scene = scene
        self.config = config
        self.num_steps = config.num_steps
        self.obj_boxes, self.obj_speed = scene.object_boxes(config.tracker.dt_s, self.num_steps)
        self.obj_class = scene.object_classes()
        self.route = RouteProgress(scene.route_xy, scene.ego_pose, scene.route_s, scene.maneuvers)
        self.lanes = [np.asarray(lane, float) for lane in scene.lanes]
        ids = scene.lane_ids or [""] * len(self.lanes)
        self.lane_internal = np.array([i.startswith(":") for i in ids], dtype=bool)
        self.geometry = _pdm.SceneGeometry(
            drivable_area=scene.drivable_area, lanes=self.lanes,
            lane_internal=self.lane_internal, lane_half_width_m=config.lane_half_width_m)
        self.collisions = _pdm.CollisionScorer(
            self.geometry, self.obj_boxes.reshape(-1, self.num_steps + 1, 5), self.obj_speed,
            self.obj_class == ObjectClass.STATIC, metrics.collision_params(config))

    def areas(self, boxes: np.ndarray) -> metrics.EgoAreas:
        """EgoAreas of world boxes (N, 5) (C++: sng._pdm.SceneGeometry.Areas)."""
        a = self.geometry.Areas(np.asarray(boxes, float).reshape(-1, 5))
        return metrics.EgoAreas(a["multiple_lanes"], a["off_road"], a["in_intersection"])


def collision_scores(ctx: SceneContext, boxes: np.ndarray,
                     speed: np.ndarray) -> dict[str, np.ndarray]:
    """NC, first at-fault collision step, TTC and DAC (B,) of ego boxes (B, T+1, 5) at speeds
    (B, T+1) in a scene: one C++ call (sng._pdm.CollisionScorer, GIL released)."""
    return ctx.collisions.Score(boxes, speed)


def comfort_signals(states: SimulatedStates, ego_states: np.ndarray,
                    dt_s: float) -> dict[str, np.ndarray]:
    """NAVSIM's comfort signals (sng.comfort.navsim_signals) of simulated plans (B, T+1) from
    their egos' states (B, 4) vx, vy, ax, ay: the acceleration of NAVSIM's state k is the one
    applied from step k - 1 to k (our tracker's accel[k - 1]), the first state's the ego's own
    (ax, ay); NAVSIM's kinematic bicycle sets the lateral acceleration to 0 after it."""
    b, n = states.accel.shape
    ego_states = np.asarray(ego_states, dtype=float).reshape(b, 4)
    ax = np.empty((b, n))
    ay = np.zeros((b, n))
    if n:
        ax[:, 0], ay[:, 0] = ego_states[:, 2], ego_states[:, 3]
        ax[:, 1:] = states.accel[:, :-1]
    return navsim_signals(ax, ay, states.yaw, dt_s)


def centre_progress(ctx: SceneContext, boxes: np.ndarray) -> np.ndarray:
    """(B,) progress [m] of the ego box centre along the route from the first to the last step,
    clipped at 0 (NAVSIM's PDMScorer._calculate_progress); boxes (B, T+1, 5) world."""
    boxes = np.asarray(boxes, dtype=float)
    if not len(boxes):
        return np.zeros(0)
    ends = boxes[:, [0, -1], :3].reshape(-1, 3)
    s = ctx.route.s_and_lateral(ends)[0].reshape(-1, 2)
    return np.maximum(s[:, 1] - s[:, 0], 0.0)


@dataclass
class PdmResult:
    """Per-plan metrics (B,) and the simulated ego motion behind them."""

    nc: np.ndarray
    dac: np.ndarray
    ttc: np.ndarray
    c: np.ndarray
    ep: np.ndarray
    pdms: np.ndarray
    progress_m: np.ndarray            # (B,) centre's route progress, first to last step, >= 0
    first_collision_step: np.ndarray
    states: SimulatedStates
    world_poses: np.ndarray           # (B, T+1, 3) simulated rear-axle poses, world frame
    reference_progress_m: float | None = None   # EP's reference (None: the plans of the call)
    extra: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.pdms)

    def row(self, i: int) -> dict[str, float]:
        if not -len(self) <= i < len(self):
            raise IndexError(f"PdmResult.row({i}): the result has {len(self)} plans")
        return {"nc": float(self.nc[i]), "dac": float(self.dac[i]), "ttc": float(self.ttc[i]),
                "c": float(self.c[i]), "ep": float(self.ep[i]), "pdms": float(self.pdms[i]),
                "progress_m": float(self.progress_m[i]),
                "first_collision_step": int(self.first_collision_step[i])}


class PdmScorer:
    def __init__(self, config: PdmConfig | None = None) -> None:
        self.config = config or PdmConfig()
        self._contexts: OrderedDict[str, SceneContext] = OrderedDict()

    def context(self, scene: Scene) -> SceneContext:
        """The scene's context, cached by scene id (least recently used out beyond
        MAX_CONTEXTS; a call over many scenes holds its own list, see contexts)."""
        ctx = self._contexts.get(scene.scene_id)
        if ctx is None or ctx.scene is not scene:
            ctx = SceneContext(scene, self.config)
            self._contexts[scene.scene_id] = ctx
            while len(self._contexts) > MAX_CONTEXTS:
                self._contexts.popitem(last=False)
        else:
            self._contexts.move_to_end(scene.scene_id)
        return ctx

    def contexts(self, scenes: list[Scene]) -> list[SceneContext]:
        """Contexts of scenes, each built once for the call however many scenes it has."""
        return [self.context(sc) for sc in scenes]

    def score(self, scene: Scene, plans: np.ndarray,
              reference_progress_m: float | None = None) -> PdmResult:
        """Score plans (B, 8, 3) or (8, 3) in the ego frame of the scene (B = 0: an empty
        result). reference_progress_m: EP's reference raw progress [m] (each plan against it
        alone); None: EP over the plans of this call."""
        return self.score_many([scene], [plans], [reference_progress_m])[0]

    def score_many(self, scenes: list[Scene], plans: list[np.ndarray],
                   reference_progress_m: list[float | None] | None = None,
                   contexts: list[SceneContext] | None = None) -> list[PdmResult]:
        """Score plans[i] (B_i, 8, 3) in scenes[i]; one simulation call for all plans.
        reference_progress_m[i]: as in score (None or omitted: EP over each scene's plans).
        contexts: the scenes' contexts when the caller holds them already (self.contexts)."""
        if len(scenes) != len(plans):
            raise ValueError(f"score_many: {len(scenes)} scenes but {len(plans)} plan sets")
        if reference_progress_m is None:
            reference_progress_m = [None] * len(scenes)
        if len(reference_progress_m) != len(scenes):
            raise ValueError(f"score_many: {len(scenes)} scenes but "
                             f"{len(reference_progress_m)} reference progresses")
        cfg = self.config
        batches = [check_plans(p) for p in plans]
        sizes = [len(p) for p in batches]
        if not scenes:
            return []
        if contexts is None:
            contexts = self.contexts(scenes)
        # Each plan starts from its scene's ego state: speed vx, and the actuators' acceleration
        # and steering angle (initial_actuators) behind the tracker's lag.
        ego_states = np.concatenate([np.repeat(np.asarray(sc.ego_state, float)[None], n, 0)
                                     for sc, n in zip(scenes, sizes)])
        accel0, steer0 = initial_actuators(ego_states, cfg.ego)
        states = simulate_plans(np.concatenate(batches), ego_states[:, 0], cfg.tracker, cfg.ego,
                                cfg.num_steps, accel0, steer0)
        signals = comfort_signals(states, ego_states, cfg.tracker.dt_s)
        c_all = within_bounds(signals, cfg.comfort)
        out = []
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        for i, _scene in enumerate(scenes):
            sl = slice(offsets[i], offsets[i + 1])
            sub = SimulatedStates(states.x[sl], states.y[sl], states.yaw[sl], states.speed[sl],
                                  states.accel[sl], states.steer[sl])
            out.append(self._score_states(contexts[i], sub, c_all[sl], reference_progress_m[i],
                                          {k: v[sl] for k, v in signals.items()}))
        return out

    def _score_states(self, ctx: SceneContext, states: SimulatedStates, c: np.ndarray,
                      reference_progress_m: float | None, signals: dict) -> PdmResult:
        cfg = self.config
        world = ego_to_world(states.poses(), ctx.scene.ego_pose)            # (B, T+1, 3)
        boxes = center_boxes(world, cfg.ego)                                # (B, T+1, 5)
        scores = collision_scores(ctx, boxes, states.speed)                 # NC, TTC, DAC
        nc, dac, ttc = scores["nc"], scores["dac"], scores["ttc"]
        progress = centre_progress(ctx, boxes)
        ep = metrics.ego_progress(progress, nc * dac, reference_progress_m, cfg)
        pdms = metrics.pdm_score(nc, dac, ttc, ep, c, cfg)
        return PdmResult(nc, dac, ttc, c, ep, pdms, progress,
                         scores["first_collision_step"].astype(int), states, world,
                         reference_progress_m, {"comfort_signals": signals})
