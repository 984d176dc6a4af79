"""The PDM sub-metrics (NAVSIM v1.1, ANCHORS.md section 5) over batched arrays: B plans, T + 1
simulated steps. NC, TTC and DAC are C++ (sng._pdm.CollisionScorer, cpp/pdm/collision_metrics.h,
called by sng.eval.pdm); comfort, EP and the score's formula are here, after NAVSIM's
pdm_comfort_metrics.py (ego_is_comfortable) and PDMScorer._aggregate_scores."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sng import _pdm
from sng.eval.config import ComfortBounds, PdmConfig
from sng.eval.savgol import savgol_filter, savgol_matrix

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

    def multiple_lanes_or_off_road(self) -> np.ndarray:
        """Where a lateral hit is the ego's fault (NAVSIM's NC: a junction does not count)."""
        return self.multiple_lanes | self.off_road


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


def is_at_fault(kind: int, ego_in_multiple_lanes_or_off_road: bool) -> bool:
    """Front hits and hits of stopped objects are the ego's fault; lateral ones only while the ego
    is in multiple lanes or off the road (EgoAreas.multiple_lanes_or_off_road; NAVSIM's
    _calculate_no_at_fault_collision; C++: sng._pdm.IsAtFault)."""
    return bool(_pdm.IsAtFault(_pdm.CollisionKind(int(kind)),
                               bool(ego_in_multiple_lanes_or_off_road)))


# NAVSIM's comfort filters (pdm_comfort_metrics.py; its windows are min(window, number of states))
ACCEL_POLYORDER = 2                # _extract_ego_acceleration: savgol order 2 ...
ACCEL_SMOOTHING_WINDOW = 8         # ... window 8 before differentiating (jerk); lon / lat
# accelerations use the window = all states (_compute_lon_acceleration: window_length=n_time)
JERK_POLYORDER = 2                 # _extract_ego_jerk: first derivative, order 2, window = all
YAW_WINDOW = 5                     # _extract_ego_yaw_rate: the default window of
# _approximate_derivatives (the window_length argument it is given is not passed on)
YAW_RATE_POLYORDER = 2             # _compute_yaw_rate: first derivative, order 2
YAW_ACCEL_POLYORDER = 3            # _compute_yaw_accel: second derivative, order 3
COMFORT_DECIMALS = 8               # every signal rounded to 8 decimals before the bounds


def phase_unwrap(headings: np.ndarray) -> np.ndarray:
    """NAVSIM's _phase_unwrap: headings - 2 pi x cumsum(round(diff / 2 pi)) along the last axis."""
    h = np.asarray(headings, dtype=float)
    adjust = np.zeros_like(h)
    adjust[..., 1:] = np.cumsum(np.round(np.diff(h, axis=-1) / (2 * np.pi)), axis=-1)
    return h - 2 * np.pi * adjust


def pdm_comfort_signals(accel_x: np.ndarray, accel_y: np.ndarray, heading: np.ndarray,
                        dt_s: float) -> dict[str, np.ndarray]:
    """NAVSIM's six comfort quantities (B, N) of N simulated states (ego_is_comfortable): the
    states' longitudinal / lateral acceleration accel_x / accel_y [m/s^2] (NAVSIM's kinematic
    bicycle: the applied, lagged acceleration and 0 after the first state) and heading [rad].

    lon / lat accel: Savitzky-Golay (order 2, window N) of accel_x / accel_y; jerk / lon. jerk:
    the first derivative (order 2, window N) of |a| / accel_x after smoothing them with order 2,
    window 8; yaw rate / yaw accel: first (order 2) / second (order 3) derivative of the
    unwrapped heading, window 5; every result rounded to 8 decimals (scipy's savgol_filter,
    mode "interp": sng.eval.savgol)."""
    ax = np.asarray(accel_x, dtype=float)
    ay = np.asarray(accel_y, dtype=float)
    n = ax.shape[-1]
    r = COMFORT_DECIMALS

    def smooth(a: np.ndarray, window: int) -> np.ndarray:
        return np.round(savgol_filter(a, min(window, n), ACCEL_POLYORDER), r)

    def jerk(a: np.ndarray) -> np.ndarray:
        return np.round(savgol_filter(smooth(a, ACCEL_SMOOTHING_WINDOW), n, JERK_POLYORDER,
                                      deriv=1, delta=dt_s), r)

    h = phase_unwrap(heading)
    w = min(YAW_WINDOW, n)
    return {"lon_accel": smooth(ax, n), "lat_accel": smooth(ay, n),
            "jerk": jerk(np.hypot(ax, ay)), "lon_jerk": jerk(ax),
            "yaw_rate": np.round(savgol_filter(h, w, YAW_RATE_POLYORDER, 1, dt_s), r),
            "yaw_accel": np.round(savgol_filter(h, w, YAW_ACCEL_POLYORDER, 2, dt_s), r)}


def comfort_signals(x: np.ndarray, y: np.ndarray, yaw: np.ndarray, speed: np.ndarray, dt_s: float,
                    window: int) -> dict[str, np.ndarray]:
    """Filtered kinematic signals (B, T+1) of a driven pose sequence (no acceleration states):
    the closed loop's Comfortness over 20-frame segments (sng.eval.closed_loop). Not the PDM
    score's C, which is pdm_comfort_signals on the simulated states."""
    n = speed.shape[1]
    w = min(window, n if n % 2 else n - 1)      # odd, within the signal (scipy's "interp")
    order = min(2, w - 1)
    d1 = savgol_matrix(n, w, order, 1, dt_s)
    d2 = savgol_matrix(n, w, order, 2, dt_s)
    yaw_u = np.unwrap(yaw, axis=1)
    lon_accel = speed @ d1.T
    yaw_rate = yaw_u @ d1.T
    yaw_accel = yaw_u @ d2.T
    lat_accel = speed * yaw_rate
    accel_mag = np.hypot(lon_accel, lat_accel)
    return {"lon_accel": lon_accel, "lat_accel": lat_accel, "jerk": accel_mag @ d1.T,
            "lon_jerk": lon_accel @ d1.T, "yaw_rate": yaw_rate, "yaw_accel": yaw_accel}


def comfort(signals: dict[str, np.ndarray], bounds: ComfortBounds) -> np.ndarray:
    """C (B,): 1 when all six filtered signals stay strictly within NAVSIM's bounds at every step
    (_within_bound: min < x < max)."""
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
