"""Comfort, one home for it: NAVSIM's six comfort bounds, the Savitzky-Golay filter (as scipy
computes it), the signals of each use and the bounds check.

Three inputs, one filter and one set of bounds:

- ``navsim_signals(accel_x, accel_y, heading, dt_s)``: the PDM score's C (NAVSIM v1.1's
  ego_is_comfortable) on the simulated states of a plan (sng.eval.pdm);
- ``driven_signals(x, y, yaw, speed, dt_s, window)``: the closed loop's Comfortness
  (Bench2Drive), derivatives of driven poses (sng.eval.closed_loop);
- ``logged_signals(accel_x, accel_y, yaw_rate, dt_s, window)``: the expert's own logged
  accelerations and yaw rate (sng.world.checks);

and ``within_bounds(signals, bounds)`` -> 1 / 0 per row. Definitions: docs/definitions.md.

Savitzky-Golay filtering as scipy.signal.savgol_filter computes it with its default
mode="interp" (the mode NAVSIM's pdm_comfort_metrics.py uses: it passes none), batched over the
last axis. Written from scipy's documented algorithm (scipy >= 1.8, which accepts even windows),
not copied from it:

- interior samples i (window // 2 <= i < n - window // 2): the least-squares polynomial of degree
  `polyorder` through the `window` samples starting at i - (window - 1) // 2, evaluated (or its
  `deriv`-th derivative) at the window's middle, sample position (window - 1) / 2 inside it. For an
  even window that is half a sample after i (scipy's savgol_coeffs pos = window / 2 - 0.5 applied
  by ndimage.convolve1d), so an even window shifts the interior by +0.5 sample (scipy issue
  24512);
- the first and last window // 2 samples: the polynomial fitted to the first / last `window`
  samples, evaluated at those samples (scipy's _fit_edges_polyfit).

The filter is linear, so it is a matrix (n, n), built once per (n, window, polyorder, deriv,
delta) and applied as x @ M.T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True)
class ComfortBounds:
    """NAVSIM's comfort bounds (docs/definitions.md, section 4), on filtered 10 Hz states."""

    min_lon_accel_mps2: float = -4.05
    max_lon_accel_mps2: float = 2.40
    max_abs_lat_accel_mps2: float = 4.89
    max_abs_jerk_mps3: float = 8.37
    max_abs_lon_jerk_mps3: float = 4.13
    max_abs_yaw_rate_radps: float = 0.95
    max_abs_yaw_accel_radps2: float = 1.93


def _derivative_row(positions: np.ndarray, polyorder: int, deriv: int) -> np.ndarray:
    """(len(positions), polyorder + 1): d^deriv/dt^deriv of t^p at the positions."""
    out = np.zeros((len(positions), polyorder + 1))
    for p in range(deriv, polyorder + 1):
        out[:, p] = math.factorial(p) / math.factorial(p - deriv) * positions ** (p - deriv)
    return out


@lru_cache(maxsize=64)
def savgol_matrix(n: int, window: int, polyorder: int, deriv: int = 0,
                  delta: float = 1.0) -> np.ndarray:
    """(n, n) matrix M with x @ M.T = scipy.signal.savgol_filter(x, window, polyorder, deriv,
    delta, mode="interp") along the last axis. Read-only (cached)."""
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"savgol_matrix: n must be an int >= 1, got {n!r}")
    if not (isinstance(window, int) and 1 <= window <= n):
        raise ValueError(f"savgol_matrix: window must be an int in [1, n = {n}] "
                         f"(mode 'interp'), got {window!r}")
    if not (isinstance(polyorder, int) and 0 <= polyorder < window):
        raise ValueError(f"savgol_matrix: polyorder must be an int in [0, window = {window}), "
                         f"got {polyorder!r}")
    if not (isinstance(deriv, int) and deriv >= 0):
        raise ValueError(f"savgol_matrix: deriv must be an int >= 0, got {deriv!r}")
    if not (math.isfinite(delta) and delta > 0):
        raise ValueError(f"savgol_matrix: delta must be finite and > 0, got {delta!r}")
    out = np.zeros((n, n))
    if deriv > polyorder:          # scipy: the derivative of the fit is 0
        out.setflags(write=False)
        return out
    scale = 1.0 / delta**deriv
    t = np.arange(window, dtype=float)
    # Least-squares polynomial coefficients (increasing powers) of a window: pinv(V) @ samples.
    fit = np.linalg.pinv(np.vander(t, polyorder + 1, increasing=True))    # (order+1, window)
    half = window // 2
    middle = _derivative_row(np.array([(window - 1) / 2.0]), polyorder, deriv) @ fit
    for i in range(half, n - half):
        start = i - (window - 1) // 2
        out[i, start:start + window] = middle[0] * scale
    edge = _derivative_row(t, polyorder, deriv) @ fit * scale             # (window, window)
    out[:half, :window] = edge[:half]
    out[n - half:, n - window:] = edge[window - half:]
    out.setflags(write=False)
    return out


def savgol_filter(x: np.ndarray, window: int, polyorder: int, deriv: int = 0,
                  delta: float = 1.0) -> np.ndarray:
    """scipy.signal.savgol_filter(x, window, polyorder, deriv, delta, axis=-1, mode="interp")."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 0:
        raise ValueError("savgol_filter: x must have at least one axis, got a scalar")
    return x @ savgol_matrix(x.shape[-1], window, polyorder, deriv, float(delta)).T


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


def navsim_signals(accel_x: np.ndarray, accel_y: np.ndarray, heading: np.ndarray,
                        dt_s: float) -> dict[str, np.ndarray]:
    """NAVSIM's six comfort quantities (B, N) of N simulated states (ego_is_comfortable): the
    states' longitudinal / lateral acceleration accel_x / accel_y [m/s^2] (NAVSIM's kinematic
    bicycle: the applied, lagged acceleration and 0 after the first state) and heading [rad].

    lon / lat accel: Savitzky-Golay (order 2, window N) of accel_x / accel_y; jerk / lon. jerk:
    the first derivative (order 2, window N) of |a| / accel_x after smoothing them with order 2,
    window 8; yaw rate / yaw accel: first (order 2) / second (order 3) derivative of the
    unwrapped heading, window 5; every result rounded to 8 decimals (scipy's savgol_filter,
    mode "interp": savgol_filter)."""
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


def driven_signals(x: np.ndarray, y: np.ndarray, yaw: np.ndarray, speed: np.ndarray, dt_s: float,
                    window: int) -> dict[str, np.ndarray]:
    """Filtered kinematic signals (B, T+1) of a driven pose sequence (no acceleration states):
    the closed loop's Comfortness over 20-frame segments (sng.eval.closed_loop). Not the PDM
    score's C, which is navsim_signals on the simulated states."""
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


def logged_signals(accel_x: np.ndarray, accel_y: np.ndarray, yaw_rate: np.ndarray, dt_s: float,
                   window: int) -> dict[str, np.ndarray]:
    """Filtered signals (B, N) of logged accelerations [m/s^2] and yaw rate [rad/s] (the world's
    expert, sng.world.checks): lon / lat acceleration and yaw rate smoothed (order 2), jerk (of
    |a|), lon. jerk and yaw acceleration as first derivatives (order 2), each over ``window``
    states (at most the signal's length, odd)."""
    ax = np.asarray(accel_x, dtype=float)
    ay = np.asarray(accel_y, dtype=float)
    yr = np.asarray(yaw_rate, dtype=float)
    n = ax.shape[-1]
    w = min(window, n if n % 2 else n - 1)
    if w < 1:
        return {k: np.zeros_like(ax) for k in SIGNALS}
    order = min(2, w - 1)
    smooth = savgol_matrix(n, w, order)
    d1 = savgol_matrix(n, w, order, 1, dt_s)     # all zeros for order 0 (a single state)
    return {"lon_accel": ax @ smooth.T, "lat_accel": ay @ smooth.T, "yaw_rate": yr @ smooth.T,
            "jerk": np.hypot(ax, ay) @ d1.T, "lon_jerk": ax @ d1.T, "yaw_accel": yr @ d1.T}


SIGNALS = ("lon_accel", "lat_accel", "jerk", "lon_jerk", "yaw_rate", "yaw_accel")


def within_bounds(signals: dict[str, np.ndarray], bounds: ComfortBounds) -> np.ndarray:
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
