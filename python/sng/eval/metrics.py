"""The PDM sub-metrics (NAVSIM v1.1, docs/definitions.md) over batched arrays: B plans, T + 1
simulated steps. NC, TTC and DAC are C++ (sng._pdm.CollisionScorer, cpp/pdm/collision_metrics.h,
called by sng.eval.pdm); comfort is sng.comfort (NAVSIM's pdm_comfort_metrics.py); EP and the
score's formula are here, after NAVSIM's PDMScorer._aggregate_scores."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sng import _pdm
from sng.eval.config import PdmConfig

# nuPlan collision types: the bound C++ enum (cpp/pdm/collision_metrics.h)
STOPPED_EGO, STOPPED_TRACK, ACTIVE_FRONT, ACTIVE_REAR, ACTIVE_LATERAL = (
    int(_pdm.CollisionKind.kStoppedEgo), int(_pdm.CollisionKind.kStoppedTrack),
    int(_pdm.CollisionKind.kActiveFront), int(_pdm.CollisionKind.kActiveRear),
    int(_pdm.CollisionKind.kActiveLateral))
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

    def multiple_lanes_or_off_road(self) -> np.ndarray:
        """Where a lateral hit is the ego's fault (NAVSIM's NC: a junction does not count)."""
        return self.multiple_lanes | self.off_road


@lru_cache(maxsize=8)
def collision_params(config: PdmConfig) -> _pdm.CollisionMetricParams:
    """The C++ NC / TTC parameters of a configuration (sng._pdm)."""
    steps = [round(h / config.tracker.dt_s) for h in config.ttc_horizons_s]
    return _pdm.CollisionMetricParams(
        stopped_speed_mps=config.stopped_speed_mps, ttc_min_speed_mps=config.ttc_min_speed_mps,
        ahead_angle_rad=config.ahead_angle_rad, behind_angle_rad=config.behind_angle_rad,
        static_collision_score=config.static_collision_score,
        lane_half_width_m=config.lane_half_width_m,
        ttc_horizons_s=[float(h) for h in config.ttc_horizons_s], ttc_horizon_steps=steps,
        rear_axle_to_center_m=config.ego.rear_axle_to_center_m,
        ignore_initial_overlaps=config.ignore_initial_overlaps)


def collision_type(ego_box: np.ndarray, ego_speed: float, obj_box: np.ndarray, obj_speed: float,
                   config: PdmConfig) -> int:
    """nuPlan's collision classification of one (ego, object) contact, boxes (5,): stopped ego,
    stopped track, rear, front bumper, lateral (C++: sng._pdm.ClassifyCollision, the same rules
    the PDM score's NC applies, cpp/pdm/collision_metrics.h)."""
    return int(_pdm.ClassifyCollision(np.asarray(ego_box, float), float(ego_speed),
                                      np.asarray(obj_box, float), float(obj_speed),
                                      collision_params(config)))


def is_at_fault(kind: int, ego_in_multiple_lanes_or_off_road: bool) -> bool:
    """Front hits and hits of stopped objects are the ego's fault; lateral ones only while the ego
    is in multiple lanes or off the road (EgoAreas.multiple_lanes_or_off_road; NAVSIM's
    _calculate_no_at_fault_collision; C++: sng._pdm.IsAtFault)."""
    return bool(_pdm.IsAtFault(_pdm.CollisionKind(int(kind)),
                               bool(ego_in_multiple_lanes_or_off_road)))


def ego_progress(progress_m: np.ndarray, multiplicative: np.ndarray,
                 reference_m: float | None, config: PdmConfig) -> np.ndarray:
    """EP (B,) as NAVSIM's PDMScorer._aggregate_scores: raw = progress (clipped at 0) x the
    multiplicative metrics (NC x DAC); each plan's divisor is the best raw progress of the pair
    {plan, reference} (reference_m: the PDM-Closed reference's raw progress, NAVSIM's
    navsim/evaluate/pdm_score.py scoring each agent plan with PDM-Closed only), or, with
    reference_m None, of all plans together (PDM-Closed scoring its own proposals). EP =
    raw / divisor when the divisor > ep_min_progress_m, else 1, and 0 where NC x DAC = 0."""
    mult = np.asarray(multiplicative, dtype=float)
    weighted = np.maximum(np.asarray(progress_m, dtype=float), 0.0) * mult
    if reference_m is None:
        best = np.full_like(weighted, weighted.max(initial=0.0))
    else:
        if not math.isfinite(reference_m):
            raise ValueError(f"ego_progress: reference_m must be finite or None, got "
                             f"{reference_m!r}")
        best = np.maximum(weighted, max(float(reference_m), 0.0))
    far = best > config.ep_min_progress_m
    return np.where(far, weighted / np.where(far, best, 1.0),
                    np.where(mult == 0.0, 0.0, 1.0))


def pdm_score(nc: np.ndarray, dac: np.ndarray, ttc: np.ndarray, ep: np.ndarray, c: np.ndarray,
              config: PdmConfig) -> np.ndarray:
    """PDMS = NC x DAC x (w_ttc TTC + w_ep EP + w_c C) / (w_ttc + w_ep + w_c)."""
    w = config.ttc_weight + config.ep_weight + config.comfort_weight
    return nc * dac * (config.ttc_weight * ttc + config.ep_weight * ep
                       + config.comfort_weight * c) / w
