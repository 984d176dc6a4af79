"""The PDM sub-metrics (NAVSIM v1.1, ANCHORS.md section 5) over batched arrays: B plans, T + 1
simulated steps. NC, TTC and DAC are C++ (sng._pdm.CollisionScorer, cpp/pdm/collision_metrics.h,
called by sng.eval.pdm); comfort, EP and the score's formula are here."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sng import _pdm
from sng.eval.config import ComfortBounds, PdmConfig
from sng.eval.geometry import savgol_matrix

# nuPlan collision types (= sng._pdm.CollisionKind values)
STOPPED_EGO, STOPPED_TRACK, ACTIVE_FRONT, ACTIVE_REAR, ACTIVE_LATERAL = range(5)
COLLISION_TYPE_NAMES = ("stopped_ego", "stopped_track", "active_front", "active_rear",
                        "active_lateral")


@dataclass
class EgoAreas:
    """Where each ego box is (N,): across lanes, any corner off the drivable area, in a junction."""

    multiple_lanes: np.ndarray
    off_road: np.ndarray
    in_intersection: np.ndarray

    def any(self) -> np.ndarray:
        return self.multiple_lanes | self.off_road | self.in_intersection


@lru_cache(maxsize=8)
def _collision_params(config: PdmConfig) -> _pdm.CollisionMetricParams:
    from sng.eval.pdm import collision_params

    return collision_params(config)


def collision_type(ego_box: np.ndarray, ego_speed: float, obj_box: np.ndarray, obj_speed: float,
                   config: PdmConfig) -> int:
    """nuPlan's collision classification of one (ego, object) contact, boxes (5,): stopped ego,
    stopped track, rear, front bumper, lateral (C++: sng._pdm.ClassifyCollision, the same rules
    the PDM score's NC applies, cpp/pdm/collision_metrics.h)."""
    return int(_pdm.ClassifyCollision(np.asarray(ego_box, float), float(ego_speed),
                                      np.asarray(obj_box, float), float(obj_speed),
                                      _collision_params(config)))


def is_at_fault(kind: int, areas_any: bool) -> bool:
    """Front hits and hits of stopped objects are the ego's fault; lateral ones only while the ego
    straddles lanes, is off the road or in a junction (C++: sng._pdm.IsAtFault)."""
    return bool(_pdm.IsAtFault(_pdm.CollisionKind(int(kind)), bool(areas_any)))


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
