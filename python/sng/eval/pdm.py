"""NAVSIM v1.1 PDM score of ego-frame plans against a scene (ANCHORS.md section 5).

    scorer = PdmScorer()
    result = scorer.score(scene, plans)          # plans (B, 8, 3) or (8, 3), ego frame
    result.pdms[0], result.row(0)                # per plan: nc, dac, ttc, c, ep, pdms, ...

EP needs the best progress of a reference planner (PDM-Closed-style, sng.eval.reference): pass
`reference_progress_m`, or use `score_with_reference`, which runs the reference (cached per
scene id) and scores both together.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sng import collision
from sng.eval import metrics
from sng.eval.config import PdmConfig
from sng.eval.geometry import ego_to_world, polyline_distance, project_points
from sng.eval.route import RouteProgress
from sng.eval.scene import Scene
from sng.eval.simulation import SimulatedStates, center_boxes, check_plans, simulate_plans


class SceneContext:
    """Everything about a scene the scorer reuses across plans: areas, object boxes, route."""

    def __init__(self, scene: Scene, config: PdmConfig) -> None:
        self.scene = scene
        self.config = config
        self.num_steps = config.num_steps
        self.area = collision.DrivableArea(scene.drivable_area)
        self.obj_boxes, self.obj_speed = scene.object_boxes(config.tracker.dt_s, self.num_steps)
        self.obj_class = scene.object_classes()
        self.route = RouteProgress(scene.route_xy, scene.ego_pose, scene.route_s, scene.maneuvers)
        self.lanes = [np.asarray(lane, float) for lane in scene.lanes]
        ids = scene.lane_ids or [""] * len(self.lanes)
        self.lane_internal = np.array([i.startswith(":") for i in ids], dtype=bool)
        steps = np.round(np.asarray(config.ttc_horizons_s) / config.tracker.dt_s).astype(int)
        t = np.arange(self.num_steps + 1)
        self.ttc_time_index = np.minimum(t[:, None] + steps[None], self.num_steps)  # (T+1, K)

    def areas(self, boxes: np.ndarray) -> metrics.EgoAreas:
        """EgoAreas of world boxes (N, 5)."""
        boxes = np.asarray(boxes, float).reshape(-1, 5)
        n = len(boxes)
        off_road = ~self.area.CornersInside(boxes).all(axis=1)
        multiple = np.zeros(n, dtype=bool)
        junction = np.zeros(n, dtype=bool)
        if self.lanes:
            dist = polyline_distance(boxes[:, :2], self.lanes)              # (N, L)
            own = np.argmin(dist, axis=1)
            junction = self.lane_internal[own]
            corners = collision.BoxCorners(boxes)                           # (N, 4, 2)
            for lane_index in np.unique(own):
                rows = np.flatnonzero(own == lane_index)
                lane = self.lanes[lane_index]
                pts = corners[rows].reshape(-1, 2)
                if len(lane) >= 2:
                    lat = np.abs(project_points(pts, lane)[1])
                else:
                    lat = np.linalg.norm(pts - lane[0], axis=1)
                multiple[rows] = lat.reshape(-1, 4).max(axis=1) > self.config.lane_half_width_m
        return metrics.EgoAreas(multiple, off_road, junction)


@dataclass
class PdmResult:
    """Per-plan metrics (B,) and the simulated ego motion behind them."""

    nc: np.ndarray
    dac: np.ndarray
    ttc: np.ndarray
    c: np.ndarray
    ep: np.ndarray
    pdms: np.ndarray
    progress_m: np.ndarray
    first_collision_step: np.ndarray
    states: SimulatedStates
    world_poses: np.ndarray           # (B, T+1, 3) simulated rear-axle poses, world frame
    reference_progress_m: float = 0.0
    extra: dict = field(default_factory=dict)

    def row(self, i: int) -> dict[str, float]:
        return {"nc": float(self.nc[i]), "dac": float(self.dac[i]), "ttc": float(self.ttc[i]),
                "c": float(self.c[i]), "ep": float(self.ep[i]), "pdms": float(self.pdms[i]),
                "progress_m": float(self.progress_m[i]),
                "first_collision_step": int(self.first_collision_step[i])}


class PdmScorer:
    def __init__(self, config: PdmConfig | None = None) -> None:
        self.config = config or PdmConfig()
        self._contexts: dict[str, SceneContext] = {}
        self._reference: dict[str, tuple[np.ndarray, float]] = {}

    def context(self, scene: Scene) -> SceneContext:
        ctx = self._contexts.get(scene.scene_id)
        if ctx is None or ctx.scene is not scene:
            ctx = SceneContext(scene, self.config)
            if len(self._contexts) > 256:
                self._contexts.clear()
            self._contexts[scene.scene_id] = ctx
        return ctx

    def score(self, scene: Scene, plans: np.ndarray,
              reference_progress_m: float = 0.0) -> PdmResult:
        """Score plans (B, 8, 3) or (8, 3) in the ego frame of the scene."""
        return self.score_many([scene], [plans], [reference_progress_m])[0]

    def score_many(self, scenes: list[Scene], plans: list[np.ndarray],
                   reference_progress_m: list[float] | None = None) -> list[PdmResult]:
        """Score plans[i] (B_i, 8, 3) in scenes[i]; one simulation call for all plans."""
        if len(scenes) != len(plans):
            raise ValueError(f"scores_many: {len(scenes)} scenes but {len(plans)} plan sets")
        if reference_progress_m is None:
            reference_progress_m = [0.0] * len(scenes)
        cfg = self.config
        batches = [check_plans(p) for p in plans]
        sizes = [len(p) for p in batches]
        if not scenes:
            return []
        speeds = np.concatenate([np.full(n, float(sc.ego_state[0]))
                                 for sc, n in zip(scenes, sizes)])
        states = simulate_plans(np.concatenate(batches), speeds, cfg.tracker, cfg.ego,
                                cfg.num_steps)
        signals = metrics.comfort_signals(states.x, states.y, states.yaw, states.speed,
                                          cfg.tracker.dt_s, cfg.comfort_filter_window)
        c_all = metrics.comfort(signals, cfg.comfort)
        out = []
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        for i, scene in enumerate(scenes):
            sl = slice(offsets[i], offsets[i + 1])
            sub = SimulatedStates(states.x[sl], states.y[sl], states.yaw[sl], states.speed[sl],
                                  states.accel[sl], states.steer[sl])
            out.append(self._score_states(scene, sub, c_all[sl], reference_progress_m[i],
                                          {k: v[sl] for k, v in signals.items()}))
        return out

    def _score_states(self, scene: Scene, states: SimulatedStates, c: np.ndarray,
                      reference_progress_m: float, signals: dict) -> PdmResult:
        cfg = self.config
        ctx = self.context(scene)
        b, n = states.x.shape
        world = ego_to_world(states.poses(), scene.ego_pose)                # (B, T+1, 3)
        boxes = center_boxes(world, cfg.ego)                                # (B, T+1, 5)
        flat = boxes.reshape(-1, 5)
        num_obj = len(ctx.obj_boxes)

        # DAC
        corners = ctx.area.CornersInside(flat).reshape(b, n, 4)
        dac = metrics.drivable_area_compliance(corners)

        # NC and TTC
        nc = np.ones(b)
        first = np.full(b, -1)
        ttc = np.ones(b)
        if num_obj:
            steps = np.tile(np.arange(n), b)
            hits = collision.CollisionMatrixAt(flat, ctx.obj_boxes, steps).reshape(b, n, num_obj)
            for i in np.flatnonzero(hits.any(axis=(1, 2))):
                nc[i], first[i] = metrics.no_at_fault_collision(
                    hits[i], boxes[i], states.speed[i], ctx.obj_boxes, ctx.obj_speed,
                    ctx.obj_class, ctx.areas, cfg)
            k = len(cfg.ttc_horizons_s)
            proj = metrics.ttc_projection_boxes(boxes, states.speed, cfg.ttc_horizons_s)
            obj_t = ctx.obj_boxes[:, ctx.ttc_time_index]                    # (O, T+1, K, 5)
            ttc_steps = np.tile(ctx.ttc_time_index.reshape(-1), b)
            ttc_hits = collision.CollisionMatrixAt(proj.reshape(-1, 5), ctx.obj_boxes, ttc_steps)
            ttc_hits = ttc_hits.reshape(b, n, k, num_obj)
            ttc_hits &= (states.speed > cfg.ttc_min_speed_mps)[..., None, None]
            collided_before = np.logical_or.accumulate(hits, axis=1)        # (B, T+1, O)
            obj_xy = np.moveaxis(obj_t[..., :2], 0, 2)                      # (T+1, K, O, 2)
            for i in np.flatnonzero(ttc_hits.any(axis=(1, 2, 3))):
                ttc[i] = metrics.time_to_collision(ttc_hits[i], proj[i], obj_xy,
                                                   collided_before[i], ctx.areas, cfg)

        # EP
        progress = ctx.route.progress(world[:, -1])
        ep = metrics.ego_progress(progress, nc * dac, reference_progress_m, cfg)
        pdms = metrics.pdm_score(nc, dac, ttc, ep, c, cfg)
        return PdmResult(nc, dac, ttc, c, ep, pdms, progress, first, states, world,
                         reference_progress_m, {"comfort_signals": signals})
