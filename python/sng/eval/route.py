"""Arc-length progress of poses along a scene's route centerline."""

from __future__ import annotations

import numpy as np

from sng.eval.geometry import project_points


class RouteProgress:
    """Projects positions onto the route, within a window around the ego's current arc length so
    that a route that passes near itself (loops, roundabouts) does not snap to the wrong part."""

    def __init__(self, route_xy: np.ndarray, ego_xy: np.ndarray, route_s: float | None = None,
                 behind_m: float = 20.0, ahead_m: float = 250.0) -> None:
        route_xy = np.asarray(route_xy, dtype=float)
        if route_xy.ndim != 2 or route_xy.shape[1] != 2 or len(route_xy) < 2:
            raise ValueError(f"route_xy must have shape (P >= 2, 2), got {route_xy.shape}")
        seg = np.linalg.norm(np.diff(route_xy, axis=0), axis=1)
        keep = np.concatenate([[True], seg > 1e-9])
        self.route_xy = route_xy[keep]
        if len(self.route_xy) < 2:
            raise ValueError("route_xy must have at least 2 distinct points")
        self.cum_s = np.concatenate(
            [[0.0], np.cumsum(np.linalg.norm(np.diff(self.route_xy, axis=0), axis=1))])
        if route_s is None or not np.isfinite(route_s):
            route_s = float(project_points(np.asarray(ego_xy, float)[None, :2], self.route_xy)[0][0])
        self.s0 = float(route_s)
        lo = max(0, int(np.searchsorted(self.cum_s, self.s0 - behind_m)) - 1)
        hi = min(len(self.route_xy), int(np.searchsorted(self.cum_s, self.s0 + ahead_m)) + 1)
        hi = max(hi, lo + 2)
        self._window = self.route_xy[lo:hi]
        self._window_s0 = self.cum_s[lo]
        # The ego's own arc length in the window (consistent with later projections).
        self.s_ego = self.s(np.asarray(ego_xy, float)[None, :2])[0]

    @property
    def length_m(self) -> float:
        return float(self.cum_s[-1])

    def s(self, xy: np.ndarray) -> np.ndarray:
        """Route arc length (N,) of positions (N, 2)."""
        return self._window_s0 + project_points(np.asarray(xy, float).reshape(-1, 2),
                                                self._window)[0]

    def s_and_lateral(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s, lat = project_points(np.asarray(xy, float).reshape(-1, 2), self._window)
        return self._window_s0 + s, lat

    def progress(self, xy_end: np.ndarray) -> np.ndarray:
        """Progress (N,) [m] from the ego's arc length to the arc length of each end position."""
        return self.s(xy_end) - self.s_ego
