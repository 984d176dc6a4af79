"""Savitzky-Golay filtering as scipy.signal.savgol_filter computes it with its default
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
from functools import lru_cache

import numpy as np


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
