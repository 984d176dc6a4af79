"""The path oracle: a planner that drives exactly along its navigation path at the expert's
speed (privileged: the expert's arc length at each pose). It reads nothing but the path, so it
measures what the navigation path alone tells about the branch (an upper bound for a planner
that follows its path), and it is the reference planner of the responsiveness metric: mirrored
path -> mirrored plan, text and command edits -> no change, path dropped -> straight ahead."""

from __future__ import annotations

import numpy as np

from sng import core
from sng.eval.counterfactual import FACTUAL, NavigationEdit, edit_path
from sng.eval.planners import Observation
from sng.sample import FUTURE_POSES


def polyline_poses(polyline: np.ndarray, arc_m: np.ndarray) -> np.ndarray:
    """Poses (len(arc_m), 3) x, y, tangent yaw at arc lengths along a polyline (M >= 2, 2);
    past its end the last segment is extended, so a plan longer than the path keeps going."""
    pts = [np.asarray(p, dtype=float) for p in np.asarray(polyline, dtype=float)[:1]]
    for p in np.asarray(polyline, dtype=float)[1:]:
        if np.linalg.norm(p - pts[-1]) > 1e-9:      # repeated points (padding) carry no segment
            pts.append(p)
    if len(pts) < 2:
        raise ValueError("polyline: needs two distinct points")
    start = np.array(pts[:-1])
    seg = np.diff(np.array(pts), axis=0)
    length = np.linalg.norm(seg, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(length)])
    arc_m = np.asarray(arc_m, dtype=float)
    k = np.clip(np.searchsorted(cum, arc_m, side="right") - 1, 0, len(seg) - 1)
    u = (arc_m - cum[k]) / length[k]
    xy = start[k] + u[:, None] * seg[k]
    yaw = np.arctan2(seg[k, 1], seg[k, 0])
    return np.column_stack([xy, yaw])


def expert_arc_lengths(expert: np.ndarray) -> np.ndarray:
    """(8,) distance travelled along the expert's ego-frame poses from the origin [m]."""
    xy = np.concatenate([np.zeros((1, 2)), np.asarray(expert, dtype=float)[:, :2]])
    return np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))


class PathOracle:
    """Points along the clean SNG navigation path (num_points x spacing_m, no noise), at the
    expert's arc lengths; the path polyline starts at the ego (the origin)."""

    privileged = True
    takes_navigation_edits = True

    def __init__(self, num_points: int = 4, spacing_m: float = 10.0) -> None:
        if num_points < 1 or not spacing_m > 0:
            raise ValueError(f"path oracle: num_points {num_points} must be >= 1 and "
                             f"spacing_m {spacing_m} > 0")
        self.num_points, self.spacing_m = int(num_points), float(spacing_m)
        self.name = "path_oracle"

    def navigation_path(self, observation: Observation) -> tuple[np.ndarray, np.ndarray]:
        """The SNG core's path (N, 2) ego frame and mask (N,) for the observation."""
        scene = observation.scene
        route = core.Route(np.asarray(scene.route_xy, np.float64),
                           np.asarray(scene.maneuvers, np.float64))
        params = core.SngParams(num_points=self.num_points, spacing_m=self.spacing_m)
        hints = None if scene.route_s is None else np.array([scene.route_s])
        out = core.ComputeSngBatch(route, scene.ego_pose[None], np.array([scene.speed_mps]),
                                   params, s_hints=hints)
        return np.asarray(out["path"][0], float), np.asarray(out["mask"][0], float)

    def plan(self, observation: Observation, edit: NavigationEdit = FACTUAL) -> np.ndarray:
        if observation.expert is None:
            raise ValueError("path_oracle needs Observation.expert (privileged observation)")
        arc = expert_arc_lengths(observation.expert)
        path, mask = edit_path(*self.navigation_path(observation), edit)
        valid = path[mask > 0.5]
        if len(valid) == 0:          # no path: straight ahead
            valid = np.array([[1.0, 0.0]])
        poses = polyline_poses(np.concatenate([np.zeros((1, 2)), valid]), arc)
        assert poses.shape == (FUTURE_POSES, 3), poses.shape
        return poses
