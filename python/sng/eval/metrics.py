"""The PDM sub-metrics (NAVSIM v1.1, ANCHORS.md section 5), each its own small function over
batched arrays: B plans, T + 1 simulated steps, O objects."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sng import collision
from sng.eval.config import ComfortBounds, PdmConfig
from sng.eval.geometry import savgol_matrix, wrap_angle
from sng.eval.scene import CLASS_STATIC

# nuPlan collision types
STOPPED_EGO, STOPPED_TRACK, ACTIVE_FRONT, ACTIVE_REAR, ACTIVE_LATERAL = range(5)
COLLISION_TYPE_NAMES = ("stopped_ego", "stopped_track", "active_front", "active_rear",
                        "active_lateral")
_BUMPER_STRIP_M = 0.02  # [m] thickness of the box that stands for the front bumper line


@dataclass
class EgoAreas:
    """Where each ego box is (N,): across lanes, any corner off the drivable area, in a junction."""

    multiple_lanes: np.ndarray
    off_road: np.ndarray
    in_intersection: np.ndarray

    def any(self) -> np.ndarray:
        return self.multiple_lanes | self.off_road | self.in_intersection


def bearing(from_boxes: np.ndarray, to_xy: np.ndarray) -> np.ndarray:
    """|angle| (N,) between each box heading and the direction to the other centre."""
    d = to_xy[..., :2] - from_boxes[..., :2]
    return np.abs(wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - from_boxes[..., 2]))


def front_bumper_boxes(ego_boxes: np.ndarray) -> np.ndarray:
    """Thin boxes (N, 5) along the front edge of each ego box."""
    out = ego_boxes.copy()
    shift = 0.5 * (ego_boxes[..., 3] - _BUMPER_STRIP_M)
    out[..., 0] += shift * np.cos(ego_boxes[..., 2])
    out[..., 1] += shift * np.sin(ego_boxes[..., 2])
    out[..., 3] = _BUMPER_STRIP_M
    return out


def collision_type(ego_box: np.ndarray, ego_speed: float, obj_box: np.ndarray, obj_speed: float,
                   config: PdmConfig) -> int:
    """nuPlan's collision classification of one (ego, object) contact."""
    if ego_speed <= config.stopped_speed_mps:
        return STOPPED_EGO
    if obj_speed <= config.stopped_speed_mps:
        return STOPPED_TRACK
    if bearing(ego_box[None], obj_box[None])[0] > config.behind_angle_rad:
        return ACTIVE_REAR
    bumper = front_bumper_boxes(ego_box[None])[0]
    if collision.BoxesOverlap(collision.Box2(*bumper), collision.Box2(*obj_box)):
        return ACTIVE_FRONT
    return ACTIVE_LATERAL


def is_at_fault(kind: int, areas_any: bool) -> bool:
    """Front hits and hits of stopped objects are the ego's fault; lateral ones only while the ego
    straddles lanes, is off the road or in a junction."""
    return kind in (STOPPED_TRACK, ACTIVE_FRONT) or (kind == ACTIVE_LATERAL and areas_any)


def no_at_fault_collision(hits: np.ndarray, ego_boxes: np.ndarray, ego_speed: np.ndarray,
                          obj_boxes: np.ndarray, obj_speed: np.ndarray, obj_class: np.ndarray,
                          areas_fn, config: PdmConfig) -> tuple[float, int]:
    """NC of one plan. hits (T+1, O) from CollisionMatrix; only an object's first contact counts.

    Returns (score in {0, 0.5, 1}, step of the first at-fault collision or -1).
    areas_fn(boxes (N, 5)) -> EgoAreas, called only at contact steps. An object already touching
    the ego at step 0 is ignored: no plan can be blamed for a contact that precedes it (the
    world's traffic sometimes overlaps the externally placed ego)."""
    score, first = 1.0, -1
    if not hits.any():
        return score, first
    seen: set[int] = {int(o) for o in np.flatnonzero(hits[0])}
    for t, o in np.argwhere(hits):
        if o in seen:
            continue
        seen.add(int(o))
        kind = collision_type(ego_boxes[t], float(ego_speed[t]), obj_boxes[o, t],
                              float(obj_speed[o, t]), config)
        areas = bool(areas_fn(ego_boxes[t][None]).any()[0]) if kind == ACTIVE_LATERAL else False
        if not is_at_fault(kind, areas):
            continue
        value = config.static_collision_score if obj_class[o] == CLASS_STATIC else 0.0
        score = min(score, value)
        if first < 0 or t < first:
            first = int(t)
    return score, first


def drivable_area_compliance(corners_inside: np.ndarray) -> np.ndarray:
    """DAC (B,): 1 when every corner (B, T+1, 4) of every box stays in the drivable area."""
    return corners_inside.all(axis=(1, 2)).astype(float)


def ttc_projection_boxes(ego_boxes: np.ndarray, ego_speed: np.ndarray,
                         horizons_s: tuple[float, ...]) -> np.ndarray:
    """(B, T+1, K, 5): each ego box moved ahead at constant velocity by speed x horizon."""
    h = np.asarray(horizons_s)
    d = ego_speed[..., None] * h                                           # (B, T+1, K)
    out = np.repeat(ego_boxes[..., None, :], len(h), axis=-2)
    out[..., 0] += d * np.cos(ego_boxes[..., None, 2])
    out[..., 1] += d * np.sin(ego_boxes[..., None, 2])
    return out


def time_to_collision(hits: np.ndarray, projected: np.ndarray, obj_xy: np.ndarray,
                      collided_before: np.ndarray, areas_fn, config: PdmConfig) -> float:
    """TTC of one plan: 0 if a constant-velocity projection (T+1, K, 5) of the ego hits an
    object that is ahead, or any object not behind while the ego straddles lanes / is off road /
    in a junction. hits (T+1, K, O); obj_xy (T+1, K, O, 2) object centres at the projected times;
    collided_before (T+1, O): the object already touched the ego (NC counts it, TTC skips it)."""
    idx = np.argwhere(hits)
    if len(idx):
        idx = idx[~collided_before[idx[:, 0], idx[:, 2]]]
    if not len(idx):
        return 1.0
    boxes = projected[idx[:, 0], idx[:, 1]]
    ang = bearing(boxes, obj_xy[idx[:, 0], idx[:, 1], idx[:, 2]])
    if (ang < config.ahead_angle_rad).any():
        return 0.0
    lateral = ang <= config.behind_angle_rad
    if lateral.any() and areas_fn(np.unique(boxes[lateral], axis=0)).any().any():
        return 0.0
    return 1.0


def comfort_signals(x: np.ndarray, y: np.ndarray, yaw: np.ndarray, speed: np.ndarray, dt_s: float,
                    window: int) -> dict[str, np.ndarray]:
    """Filtered kinematic signals (B, T+1) from simulated states, NAVSIM's six quantities."""
    n = speed.shape[1]
    d1 = savgol_matrix(n, window, dt_s, 1)
    d2 = savgol_matrix(n, window, dt_s, 2)
    yaw_u = np.unwrap(yaw, axis=1)
    lon_accel = speed @ d1.T
    yaw_rate = yaw_u @ d1.T
    yaw_accel = yaw_u @ d2.T
    lat_accel = speed * yaw_rate
    accel_mag = np.hypot(lon_accel, lat_accel)
    return {"lon_accel": lon_accel, "lat_accel": lat_accel, "jerk": accel_mag @ d1.T,
            "lon_jerk": lon_accel @ d1.T, "yaw_rate": yaw_rate, "yaw_accel": yaw_accel}


def comfort(signals: dict[str, np.ndarray], bounds: ComfortBounds) -> np.ndarray:
    """C (B,): 1 when all six filtered signals stay within NAVSIM's bounds at every step."""
    ok = (
        (signals["lon_accel"] > bounds.min_lon_accel_mps2)
        & (signals["lon_accel"] < bounds.max_lon_accel_mps2)
        & (np.abs(signals["lat_accel"]) < bounds.max_abs_lat_accel_mps2)
        & (np.abs(signals["jerk"]) < bounds.max_abs_jerk_mps3)
        & (np.abs(signals["lon_jerk"]) < bounds.max_abs_lon_jerk_mps3)
        & (np.abs(signals["yaw_rate"]) < bounds.max_abs_yaw_rate_radps)
        & (np.abs(signals["yaw_accel"]) < bounds.max_abs_yaw_accel_radps2)
    )
    return ok.all(axis=1).astype(float)


def ego_progress(progress_m: np.ndarray, multiplicative: np.ndarray, best_other_m: float,
                 config: PdmConfig) -> np.ndarray:
    """EP (B,): progress (>= 0) x multiplicative metrics over the best such progress among these
    plans and best_other_m (the reference planner's); 1 when that best is <= ep_min_progress_m."""
    weighted = np.maximum(progress_m, 0.0) * multiplicative
    best = max(float(weighted.max(initial=0.0)), best_other_m)
    if best <= config.ep_min_progress_m:
        return np.ones_like(weighted)
    return np.clip(weighted / best, 0.0, 1.0)


def pdm_score(nc: np.ndarray, dac: np.ndarray, ttc: np.ndarray, ep: np.ndarray, c: np.ndarray,
              config: PdmConfig) -> np.ndarray:
    """PDMS = NC x DAC x (w_ttc TTC + w_ep EP + w_c C) / (w_ttc + w_ep + w_c)."""
    w = config.ttc_weight + config.ep_weight + config.comfort_weight
    return nc * dac * (config.ttc_weight * ttc + config.ep_weight * ep
                       + config.comfort_weight * c) / w
