"""PDM-Closed-style reference planner: IDM along the route centerline at several lateral offsets
and target speeds, each proposal scored with the PDM metrics (EP normalised over the proposals,
as PDM-Closed scores its own), the best one kept. Its raw progress (progress x NC x DAC) is EP's
reference, each agent plan compared with it alone (NAVSIM's navsim/evaluate/pdm_score.py scores
the agent plan together with the PDM-Closed plan only); it is also a baseline planner
(sng.eval.planners.PdmClosedPlanner)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sng import _pdm
from sng.eval.config import ReferencePlannerConfig
from sng.eval.pdm import PdmResult, PdmScorer, SceneContext
from sng.eval.scene import Scene
from sng.geometry import project_points, resample_polyline, world_to_ego
from sng.sample import FUTURE_DT_S, FUTURE_POSES

_PATH_STEP_M = 1.0       # [m] resolution of the proposal paths
_PATH_AHEAD_M = 200.0    # [m] path length ahead of the ego (beyond any 4 s travel)


@dataclass
class ReferencePlan:
    plan: np.ndarray                  # (8, 3) ego frame
    weighted_progress_m: float        # progress x NC x DAC of the chosen proposal
    proposals: np.ndarray             # (B, 8, 3)
    result: PdmResult                 # scores of all proposals
    best: int


@lru_cache(maxsize=8)
def idm_params(cfg: ReferencePlannerConfig) -> _pdm.IdmParams:
    """The C++ IDM parameters of a configuration (sng._pdm)."""
    return _pdm.IdmParams(min_gap_m=cfg.idm_min_gap_m, time_headway_s=cfg.idm_time_headway_s,
                          max_accel_mps2=cfg.idm_max_accel_mps2,
                          comfort_decel_mps2=cfg.idm_comfort_decel_mps2,
                          exponent=cfg.idm_exponent)


class ReferencePlanner:
    def __init__(self, scorer: PdmScorer | None = None,
                 config: ReferencePlannerConfig | None = None) -> None:
        self.scorer = scorer or PdmScorer()
        self.config = config or ReferencePlannerConfig()
        self._cache: dict[str, ReferencePlan] = {}

    def centerline(self, scene: Scene, ctx: SceneContext | None = None) -> np.ndarray:
        """(M, 3) route centerline x, y, tangent yaw from the ego's arc length on, 1 m apart."""
        ctx = ctx or self.scorer.context(scene)
        s0 = ctx.route.s_ego
        s = np.arange(s0, min(s0 + _PATH_AHEAD_M, ctx.route.length_m) + 1e-9, _PATH_STEP_M)
        if len(s) < 2:
            s = np.array([max(0.0, ctx.route.length_m - 1.0), ctx.route.length_m])
        return resample_polyline(ctx.route.route_xy, s)

    def proposals(self, scene: Scene, ctx: SceneContext | None = None) -> np.ndarray:
        """(len(offsets) x len(speeds), 8, 3) IDM proposals in the ego frame, offset-major (the
        IDM rollout runs in C++, sng._pdm.IdmRollout).

        Objects are placed on the centerline (arc length, lateral offset); on an offset path
        their lateral offset is shifted by the offset (arc lengths are the centerline's)."""
        cfg = self.config
        pdm = self.scorer.config
        ctx = ctx or self.scorer.context(scene)
        dt = pdm.tracker.dt_s
        limit = scene.speed_limit_mps or cfg.default_speed_limit_mps
        offsets = np.repeat(np.asarray(cfg.lateral_offsets_m, float), len(cfg.speed_fractions))
        v0 = np.tile(np.asarray(cfg.speed_fractions, float), len(cfg.lateral_offsets_m)) * limit
        num = len(offsets)
        center = self.centerline(scene, ctx)
        front = pdm.ego.rear_axle_to_center_m + 0.5 * pdm.ego.length_m
        num_obj, n1 = ctx.obj_boxes.shape[:2]
        # Objects along the centerline (O, T+1): arc length of rear and front, lateral offset
        # (inf when absent) and the corridor half width around a path.
        obj_rear = obj_front = obj_lat = half = np.zeros((0, n1))
        obj_speed = np.zeros((0, n1))
        if num_obj:
            xy = ctx.obj_boxes[..., :2].reshape(-1, 2)
            present = np.all(np.isfinite(xy), axis=1)
            s_obj = np.full(len(xy), np.nan)
            lat_obj = np.full(len(xy), np.inf)
            if present.any():
                s_obj[present], lat_obj[present] = project_points(xy[present], center[:, :2])
            s_obj, obj_lat = s_obj.reshape(num_obj, n1), lat_obj.reshape(num_obj, n1)
            half = 0.5 * (pdm.ego.width_m + ctx.obj_boxes[..., 4]) + cfg.lead_corridor_margin_m
            obj_rear = s_obj - 0.5 * ctx.obj_boxes[..., 3]                   # (O, T+1)
            obj_rear = np.where(np.isfinite(obj_rear), obj_rear, -np.inf)
            obj_front = obj_rear + ctx.obj_boxes[..., 3]
            obj_speed = ctx.obj_speed
        # Red and yellow stop lines on the route ahead: standing obstacles for every proposal
        # (a yellow one only when the ego can still stop before it at the IDM's comfortable rate).
        stops = np.zeros(0)
        lights = scene.traffic_lights
        if len(lights):
            cand = lights[lights[:, 2] < 2]
            if len(cand):
                s_l, lat_l = project_points(cand[:, :2], center[:, :2])
                v_now = scene.speed_mps
                can_stop = (s_l - front) > v_now**2 / (2 * cfg.idm_comfort_decel_mps2)
                keep = (np.abs(lat_l) < cfg.stop_line_half_width_m) & (s_l > front - 0.5) & (
                    (cand[:, 2] == 0) | can_stop)
                stops = s_l[keep] - cfg.stop_line_margin_m
        stop_gap = float(stops.min()) if len(stops) else np.inf
        s_hist = _pdm.IdmRollout(
            speed_mps=float(scene.speed_mps), desired_speed_mps=v0, lateral_offsets_m=offsets,
            rear_s=obj_rear, front_s=obj_front, speed=obj_speed, lateral_m=obj_lat,
            half_width_m=half, stop_s=stop_gap, front_m=front, dt_s=dt, num_steps=n1 - 1,
            params=idm_params(cfg))                                         # (P, T+1)
        idx = np.round(FUTURE_DT_S / dt * np.arange(1, FUTURE_POSES + 1)).astype(int)
        s_at = s_hist[:, np.minimum(idx, n1 - 1)]                             # (P, 8)
        c = resample_polyline(center[:, :2], s_at.reshape(-1)).reshape(num, FUTURE_POSES, 3)
        c[..., 0] -= offsets[:, None] * np.sin(c[..., 2])
        c[..., 1] += offsets[:, None] * np.cos(c[..., 2])
        return world_to_ego(c, scene.ego_pose)

    def plan(self, scene: Scene) -> ReferencePlan:
        return self.plan_many([scene])[0]

    def plan_many(self, scenes: list[Scene]) -> list[ReferencePlan]:
        """Reference plans of scenes (cached by scene id); one scoring call for the new ones."""
        todo = [sc for sc in scenes if sc.scene_id not in self._cache]
        if todo:
            ctxs = self.scorer.contexts(todo)   # held for the call: each built once
            props = [self.proposals(sc, ctx) for sc, ctx in zip(todo, ctxs)]
            results = self.scorer.score_many(todo, props, contexts=ctxs)
            if len(self._cache) + len(todo) > 4096:
                self._cache.clear()
            offsets = np.abs(np.repeat(np.asarray(self.config.lateral_offsets_m, float),
                                       len(self.config.speed_fractions)))  # as proposals()
            for sc, p, result in zip(todo, props, results):
                # Best PDMS; among equals a centerline proposal (PDM-Closed's argmax meets its
                # centerline proposals first), then the most progress. At a standstill every
                # proposal scores the same and an offset one, its box centre a few cm further
                # along, would step the ego 1 m aside, where getting back fails C.
                order = np.lexsort((np.arange(len(p)), -result.progress_m, offsets,
                                    -np.round(result.pdms, 9)))
                best = int(order[0])
                weighted = float(result.progress_m[best] * result.nc[best] * result.dac[best])
                self._cache[sc.scene_id] = ReferencePlan(p[best], weighted, p, result, best)
        return [self._cache[sc.scene_id] for sc in scenes]

    def score_with_reference(self, scene: Scene, plans: np.ndarray) -> PdmResult:
        """PDM score of plans with EP against this reference (computed once per scene id)."""
        return self.score_many_with_reference([scene], [plans])[0]

    def score_many_with_reference(self, scenes: list[Scene],
                                  plans: list[np.ndarray]) -> list[PdmResult]:
        """PDM scores of plans[i] in scenes[i], each plan's EP against the reference alone (the
        same whether plans are scored together or one at a time)."""
        ctxs = self.scorer.contexts(scenes)     # held for both scoring calls
        refs = self.plan_many(scenes)
        return self.scorer.score_many(scenes, plans, [r.weighted_progress_m for r in refs],
                                      contexts=ctxs)
