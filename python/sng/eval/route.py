"""Arc-length progress and lateral offset of poses along a scene's route, through the SNG core's
localisation (`sng.core.Localize`, the same projection the planner's SNG uses)."""

from __future__ import annotations

import numpy as np

from sng import core

# Hinted search window of the core's localisation for poses of a 4 s plan (>= 4 s x 37 m/s).
SEARCH_BACK_M = 20.0
SEARCH_AHEAD_M = 160.0


class RouteProgress:
    """Localises poses on the route with the ego's arc length as the hint, so that a route that
    passes near itself (loops, roundabouts) does not snap to another pass."""

    def __init__(self, route_xy: np.ndarray, ego_pose: np.ndarray, route_s: float | None = None,
                 maneuvers: np.ndarray | None = None) -> None:
        route_xy = np.asarray(route_xy, dtype=np.float64)
        if route_xy.ndim != 2 or route_xy.shape[1] != 2 or len(route_xy) < 2:
            raise ValueError(f"route_xy must have shape (P >= 2, 2), got {route_xy.shape}")
        ego_pose = np.asarray(ego_pose, dtype=np.float64)
        if ego_pose.shape != (3,):
            raise ValueError(f"ego_pose must have shape (3,), got {ego_pose.shape}")
        self._core = core
        self.route = core.Route(route_xy, np.zeros((0, 4)) if maneuvers is None
                                else np.asarray(maneuvers, np.float64))
        self.params = core.SngParams()
        self.params.search_back_m = SEARCH_BACK_M
        self.params.search_ahead_m = SEARCH_AHEAD_M
        hint = None if route_s is None or not np.isfinite(route_s) else float(route_s)
        self.s_ego = float(core.Localize(self.route, ego_pose, hint, self.params).s)

    @property
    def length_m(self) -> float:
        return float(self.route.length)

    @property
    def route_xy(self) -> np.ndarray:
        return np.asarray(self.route.points)

    def s_and_lateral(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Arc length (N,) and signed lateral offset (N,) of poses (N, 3) x, y, yaw."""
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        s = np.empty(len(poses))
        lat = np.empty(len(poses))
        for i, p in enumerate(poses):
            loc = self._core.Localize(self.route, p, self.s_ego, self.params)
            s[i], lat[i] = loc.s, loc.lateral_offset
        return s, lat

    def progress(self, poses: np.ndarray) -> np.ndarray:
        """Progress (N,) [m] from the ego's arc length to each pose's (N, 3)."""
        return self.s_and_lateral(poses)[0] - self.s_ego
