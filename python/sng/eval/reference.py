"""PDM-Closed-style reference planner: IDM along the route centerline at several lateral offsets
and target speeds, each proposal scored with the PDM metrics, the best one kept. Its progress is
EP's reference; it is also a baseline planner (sng.eval.planners.PdmClosedPlanner)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sng.eval.config import ReferencePlannerConfig
from sng.eval.geometry import project_points, resample_polyline, world_to_ego
from sng.eval.pdm import PdmResult, PdmScorer
from sng.eval.scene import Scene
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


def idm_accel(v: np.ndarray, v0: np.ndarray, gap: np.ndarray, dv: np.ndarray,
              cfg: ReferencePlannerConfig) -> np.ndarray:
    """Intelligent Driver Model acceleration; gap = inf means free road."""
    s_star = cfg.idm_min_gap_m + np.maximum(
        0.0, v * cfg.idm_time_headway_s
        + v * dv / (2.0 * np.sqrt(cfg.idm_max_accel_mps2 * cfg.idm_comfort_decel_mps2)))
    free = 1.0 - (v / np.maximum(v0, 0.1)) ** cfg.idm_exponent
    interact = (s_star / np.maximum(gap, 0.1)) ** 2
    return cfg.idm_max_accel_mps2 * (free - np.where(np.isfinite(gap), interact, 0.0))


class ReferencePlanner:
    def __init__(self, scorer: PdmScorer | None = None,
                 config: ReferencePlannerConfig | None = None) -> None:
        self.scorer = scorer or PdmScorer()
        self.config = config or ReferencePlannerConfig()
        self._cache: dict[str, ReferencePlan] = {}

    def centerline(self, scene: Scene) -> np.ndarray:
        """(M, 3) route centerline x, y, tangent yaw from the ego's arc length on, 1 m apart."""
        ctx = self.scorer.context(scene)
        s0 = ctx.route.s_ego
        s = np.arange(s0, min(s0 + _PATH_AHEAD_M, ctx.route.length_m) + 1e-9, _PATH_STEP_M)
        if len(s) < 2:
            s = np.array([max(0.0, ctx.route.length_m - 1.0), ctx.route.length_m])
        return resample_polyline(ctx.route.route_xy, s)

    def proposals(self, scene: Scene) -> np.ndarray:
        """(len(offsets) x len(speeds), 8, 3) IDM proposals in the ego frame, offset-major.

        Objects are placed on the centerline (arc length, lateral offset); on an offset path
        their lateral offset is shifted by the offset (arc lengths are the centerline's)."""
        cfg = self.config
        pdm = self.scorer.config
        ctx = self.scorer.context(scene)
        dt = pdm.tracker.dt_s
        limit = scene.speed_limit_mps or cfg.default_speed_limit_mps
        offsets = np.repeat(np.asarray(cfg.lateral_offsets_m, float), len(cfg.speed_fractions))
        v0 = np.tile(np.asarray(cfg.speed_fractions, float), len(cfg.lateral_offsets_m)) * limit
        num = len(offsets)
        center = self.centerline(scene)
        front = pdm.ego.rear_axle_to_center_m + 0.5 * pdm.ego.length_m
        num_obj, n1 = ctx.obj_boxes.shape[:2]
        if num_obj:
            xy = ctx.obj_boxes[..., :2].reshape(-1, 2)
            present = np.all(np.isfinite(xy), axis=1)
            s_obj = np.full(len(xy), np.nan)
            lat_obj = np.full(len(xy), np.inf)
            if present.any():
                s_obj[present], lat_obj[present] = project_points(xy[present], center[:, :2])
            s_obj, lat_obj = s_obj.reshape(num_obj, n1), lat_obj.reshape(num_obj, n1)
            half = 0.5 * (pdm.ego.width_m + ctx.obj_boxes[..., 4]) + cfg.lead_corridor_margin_m
            # (P, O, T+1): object in the corridor of each proposal's path
            on_path = np.abs(lat_obj[None] - offsets[:, None, None]) < half[None]
            obj_rear = s_obj - 0.5 * ctx.obj_boxes[..., 3]                   # (O, T+1)
            obj_rear = np.where(np.isfinite(obj_rear), obj_rear, -np.inf)
            obj_front = obj_rear + ctx.obj_boxes[..., 3]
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
        s_ego = np.zeros(num)
        v = np.full(num, scene.speed_mps)
        s_hist = [s_ego]
        rows = np.arange(num)
        for t in range(n1 - 1):
            gap = np.full(num, np.inf)
            dv = np.zeros(num)
            if num_obj:
                nose = (s_ego + front)[:, None]
                # A lead: in the corridor with its front beyond the ego's nose (one that overlaps
                # the nose already blocks with a zero gap).
                ahead = on_path[:, :, t] & (obj_front[None, :, t] > nose)
                g = np.where(ahead, np.maximum(obj_rear[None, :, t] - nose, 0.0), np.inf)
                j = np.argmin(g, axis=1)
                gap = g[rows, j]
                dv = np.where(np.isfinite(gap), v - ctx.obj_speed[j, t], 0.0)
            line_gap = stop_gap - (s_ego + front)
            at_line = line_gap < gap
            gap = np.where(at_line, line_gap, gap)
            dv = np.where(at_line, v, dv)
            a = np.maximum(idm_accel(v, v0, gap, dv, cfg), -v / dt)
            s_ego = s_ego + v * dt + 0.5 * a * dt * dt
            v = v + a * dt
            s_hist.append(s_ego)
        s_hist = np.stack(s_hist, 1)                                          # (P, T+1)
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
            props = [self.proposals(sc) for sc in todo]
            results = self.scorer.score_many(todo, props)
            if len(self._cache) + len(todo) > 4096:
                self._cache.clear()
            for sc, p, result in zip(todo, props, results):
                # Best PDMS; among equals the one that makes most progress.
                order = np.lexsort((-result.progress_m, -np.round(result.pdms, 9)))
                best = int(order[0])
                weighted = float(max(result.progress_m[best], 0.0) * result.nc[best]
                                 * result.dac[best])
                self._cache[sc.scene_id] = ReferencePlan(p[best], weighted, p, result, best)
        return [self._cache[sc.scene_id] for sc in scenes]

    def score_with_reference(self, scene: Scene, plans: np.ndarray) -> PdmResult:
        """PDM score of plans with EP against this reference (computed once per scene id)."""
        return self.score_many_with_reference([scene], [plans])[0]

    def score_many_with_reference(self, scenes: list[Scene],
                                  plans: list[np.ndarray]) -> list[PdmResult]:
        refs = self.plan_many(scenes)
        return self.scorer.score_many(scenes, plans, [r.weighted_progress_m for r in refs])
