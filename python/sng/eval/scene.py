"""What the scorer needs from one driving sample, and the object boxes over time at 10 Hz.

A Scene is built from a `sng.sample.Sample` (`Scene.from_sample`) or directly from arrays (the
hand-made sanity scenes of the tests). Frames as in sample.py: world x east, y north; plans are in
the ego frame (rear axle, x forward, y left) at the scene's time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sng.sample import (
    FUTURE_DT_S,
    FUTURE_POSES,
    OBJ_CLASS,
    OBJ_LENGTH,
    OBJ_VX,
    OBJ_VY,
    OBJ_WIDTH,
    OBJ_X,
    OBJECT_COLUMNS,
    Sample,
)


def _array(name: str, value: np.ndarray, shape: tuple, allow_nan: bool = False) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, a.shape)):
        raise ValueError(f"Scene.{name}: expected shape {shape}, got {a.shape}")
    if not allow_nan and not np.all(np.isfinite(a)):
        raise ValueError(f"Scene.{name}: contains NaN or inf")
    return a


@dataclass
class Scene:
    scene_id: str
    ego_pose: np.ndarray                 # (3,) world x, y, yaw of the rear axle
    ego_state: np.ndarray                # (4,) vx, vy, ax, ay, ego frame
    route_xy: np.ndarray                 # (P >= 2, 2) world route centerline, driving order
    drivable_area: list[np.ndarray]      # polygons (Q, 2), world
    objects: np.ndarray = field(default_factory=lambda: np.zeros((0, OBJECT_COLUMNS)))
    objects_future: np.ndarray | None = None  # (O, 8, 3) world x, y, yaw at 0.5..4 s; NaN = gone
    lanes: list[np.ndarray] = field(default_factory=list)   # lane centerlines (n, 2), world
    lane_ids: list[str] = field(default_factory=list)       # SUMO ids (':' = junction internal)
    maneuvers: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    route_s: float | None = None         # [m] ego arc length on the route, if known
    expert: np.ndarray | None = None     # (8, 3) expert ego-frame future [GT]
    speed_limit_mps: float | None = None
    tags: list[str] = field(default_factory=list)
    traffic_lights: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # stop line
    # x, y [m] world + state (0 red, 1 yellow, 2 green), as Sample.traffic_lights
    # (K, 4) [s0, s1, left_offset_m, right_offset_m] the same-direction lanes beside the route
    # (route_lanes_t, sng.world.routing.route_side_lanes); None = not known
    route_lanes: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.ego_pose = _array("ego_pose", self.ego_pose, (3,))
        self.ego_state = _array("ego_state", self.ego_state, (4,))
        self.route_xy = _array("route_xy", self.route_xy, (None, 2))
        if len(self.route_xy) < 2:
            raise ValueError(f"Scene.route_xy: needs at least 2 points, got {len(self.route_xy)}")
        self.objects = _array("objects", self.objects, (None, OBJECT_COLUMNS))
        n = len(self.objects)
        if self.objects_future is None:
            # Constant velocity from the current box (hand-made scenes).
            t = FUTURE_DT_S * np.arange(1, FUTURE_POSES + 1)
            fut = np.empty((n, FUTURE_POSES, 3))
            fut[..., 0] = self.objects[:, None, OBJ_X] + self.objects[:, None, OBJ_VX] * t
            fut[..., 1] = self.objects[:, None, OBJ_X + 1] + self.objects[:, None, OBJ_VY] * t
            fut[..., 2] = self.objects[:, None, OBJ_X + 2]
            self.objects_future = fut
        self.objects_future = _array("objects_future", self.objects_future,
                                     (n, FUTURE_POSES, 3), allow_nan=True)
        self.drivable_area = [_array(f"drivable_area[{i}]", p, (None, 2))
                              for i, p in enumerate(self.drivable_area)]
        self.lanes = [_array(f"lanes[{i}]", p, (None, 2)) for i, p in enumerate(self.lanes)]
        if self.lane_ids and len(self.lane_ids) != len(self.lanes):
            raise ValueError(
                f"Scene.lane_ids: {len(self.lane_ids)} ids for {len(self.lanes)} lanes")
        self.maneuvers = _array("maneuvers", self.maneuvers, (None, 4))
        if self.expert is not None:
            self.expert = _array("expert", self.expert, (FUTURE_POSES, 3))
        self.traffic_lights = _array("traffic_lights", np.reshape(self.traffic_lights, (-1, 3)),
                                     (None, 3))
        if self.route_lanes is not None:
            self.route_lanes = _array("route_lanes", np.reshape(self.route_lanes, (-1, 4)),
                                      (None, 4))

    @classmethod
    def from_sample(cls, sample: Sample, speed_limit_mps: float | None = None) -> Scene:
        return cls(scene_id=f"{sample.scene_id}@{sample.t:.1f}", ego_pose=sample.ego_pose,
                   ego_state=sample.ego_state, route_xy=sample.route_xy,
                   drivable_area=list(sample.drivable_area), objects=sample.objects,
                   objects_future=sample.objects_future, lanes=list(sample.lanes),
                   lane_ids=list(sample.lane_ids), maneuvers=sample.maneuvers,
                   route_s=sample.route_s, expert=sample.future,
                   speed_limit_mps=speed_limit_mps or getattr(sample, "speed_limit_mps", None),
                   tags=list(sample.tags), traffic_lights=sample.traffic_lights)

    @property
    def speed_mps(self) -> float:
        return float(np.hypot(self.ego_state[0], self.ego_state[1]))

    def object_classes(self) -> np.ndarray:
        return self.objects[:, OBJ_CLASS].astype(int)

    def object_boxes(self, dt_s: float, num_steps: int) -> tuple[np.ndarray, np.ndarray]:
        """Object boxes (O, num_steps + 1, 5) at t = 0, dt, ..., world frame, and speeds
        (O, num_steps + 1) [m/s]. Linear interpolation between the 2 Hz poses; NaN where gone;
        the last pose is held past 4 s."""
        n = len(self.objects)
        t_eval = dt_s * np.arange(num_steps + 1)
        t_knots = FUTURE_DT_S * np.arange(FUTURE_POSES + 1)
        poses = np.concatenate([self.objects[:, None, OBJ_X:OBJ_X + 3], self.objects_future], 1)
        poses = poses.copy()
        poses[..., 2] = np.unwrap(np.nan_to_num(poses[..., 2]), axis=1) + np.where(
            np.isnan(poses[..., 2]), np.nan, 0.0)
        boxes = np.empty((n, num_steps + 1, 5))
        t_c = np.minimum(t_eval, t_knots[-1])
        k = np.clip(np.searchsorted(t_knots, t_c, side="right") - 1, 0, FUTURE_POSES - 1)
        w = ((t_c - t_knots[k]) / FUTURE_DT_S)[None, :, None]
        boxes[..., :3] = poses[:, k] * (1 - w) + poses[:, k + 1] * w
        boxes[..., 3] = self.objects[:, None, OBJ_LENGTH]
        boxes[..., 4] = self.objects[:, None, OBJ_WIDTH]
        speeds = np.empty((n, num_steps + 1))
        seg_v = np.linalg.norm(np.diff(poses[..., :2], axis=1), axis=-1) / FUTURE_DT_S  # (O, 8)
        speeds[:] = seg_v[:, np.minimum(k, FUTURE_POSES - 1)]
        speeds[:, 0] = np.hypot(self.objects[:, OBJ_VX], self.objects[:, OBJ_VY])
        return boxes, speeds
