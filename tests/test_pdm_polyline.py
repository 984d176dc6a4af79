"""The polyline projection in C++ (sng._pdm.ProjectPoints, behind
sng.geometry.project_points) against the former numpy implementation, kept here only as
the reference: random polylines (short, long, looping, with repeated vertices) and points."""

from __future__ import annotations

import numpy as np
import pytest

from sng.geometry import project_points

_COARSE_STRIDE = 8     # vertices per coarse vertex in project_points' first pass
_FINE_WINDOW = 24      # segments each side of the coarse match searched exactly


def numpy_project_points(points: np.ndarray, polyline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The former sng.geometry.project_points (numpy). Nearest projection of points (N, 2)
    on a polyline (M, 2), M >= 2.

    Returns arc length s (N,) of the projection from the polyline start and the signed lateral
    offset (N,) (left of the driving direction positive). Long polylines (M > 64) are searched
    coarse to fine: the nearest of every 8th vertex, then the 48 segments around it exactly;
    exact unless another part of the polyline comes within reach of the point (loops)."""
    polyline = np.asarray(polyline, dtype=float)
    if polyline.ndim != 2 or polyline.shape[0] < 2 or polyline.shape[1] != 2:
        raise ValueError(f"polyline must have shape (M >= 2, 2), got {polyline.shape}")
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    a = polyline[:-1]
    d = np.diff(polyline, axis=0)
    seg_len = np.linalg.norm(d, axis=1)
    s0 = np.concatenate([[0.0], np.cumsum(seg_len)])[:-1]
    len2 = np.maximum(seg_len**2, 1e-12)
    num_seg = len(a)
    if num_seg > 64:
        coarse = polyline[::_COARSE_STRIDE]
        nearest = np.argmin(((points[:, None, :] - coarse[None]) ** 2).sum(-1), axis=1)
        lo = np.clip(nearest * _COARSE_STRIDE - _FINE_WINDOW, 0, max(num_seg - 2 * _FINE_WINDOW,
                                                                      0))
        cand = np.minimum(lo[:, None] + np.arange(2 * _FINE_WINDOW)[None], num_seg - 1)
    else:
        cand = np.broadcast_to(np.arange(num_seg)[None], (len(points), num_seg))
    ca, cd = a[cand], d[cand]                                              # (N, W, 2)
    rel = points[:, None, :] - ca
    u = np.clip((rel * cd).sum(-1) / len2[cand], 0.0, 1.0)                 # (N, W)
    diff = rel - u[..., None] * cd
    dist2 = (diff**2).sum(-1)
    j = np.argmin(dist2, axis=1)
    idx = np.arange(len(points))
    k = cand[idx, j]
    s = s0[k] + u[idx, j] * seg_len[k]
    cross = d[k, 0] * rel[idx, j, 1] - d[k, 1] * rel[idx, j, 0]
    lateral = np.sign(cross) * np.sqrt(dist2[idx, j])
    return s, lateral


def random_polyline(rng: np.random.Generator, m: int) -> np.ndarray:
    heading = np.cumsum(rng.normal(0.0, 0.15, m))
    step = rng.uniform(0.2, 2.0, m)
    step[rng.uniform(size=m) < 0.05] = 0.0                   # repeated vertices
    xy = np.cumsum(np.stack([step * np.cos(heading), step * np.sin(heading)], -1), 0)
    return xy + rng.normal(0, 100, 2)


@pytest.mark.parametrize("m", [2, 3, 10, 64, 65, 66, 200, 500])
@pytest.mark.parametrize("seed", range(4))
def test_cpp_projection_equals_numpy_reference(m: int, seed: int) -> None:
    rng = np.random.default_rng(1000 * seed + m)
    line = random_polyline(rng, m)
    lo, hi = line.min(0) - 20, line.max(0) + 20
    pts = rng.uniform(lo, hi, (300, 2))
    pts[:20] = line[rng.integers(0, m, 20)]                 # on vertices
    pts[20:25] = pts[25:30]                                  # duplicates
    s, lat = project_points(pts, line)
    s_ref, lat_ref = numpy_project_points(pts, line)
    np.testing.assert_allclose(s, s_ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(lat, lat_ref, rtol=0, atol=1e-9)


@pytest.mark.parametrize("n", [0, 1, 2, 100])
def test_sizes_and_nan(n: int) -> None:
    line = np.stack([np.arange(100.0), np.zeros(100)], -1)
    pts = np.stack([np.linspace(-5, 105, n), np.linspace(-2, 2, n)], -1)
    if n:
        pts[0, 0] = np.nan
    s, lat = project_points(pts, line)
    s_ref, lat_ref = numpy_project_points(pts, line)
    assert s.shape == lat.shape == (n,)
    np.testing.assert_allclose(s, s_ref, rtol=0, atol=1e-9)   # NaN where numpy gives NaN
    np.testing.assert_allclose(lat, lat_ref, rtol=0, atol=1e-9)


def test_bad_polyline_raises_value_error() -> None:
    with pytest.raises(ValueError, match="polyline must have shape"):
        project_points(np.zeros((1, 2)), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="polyline must have shape"):
        project_points(np.zeros((1, 2)), np.zeros((5, 3)))
