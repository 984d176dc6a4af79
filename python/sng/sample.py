"""The driving sample: what the world writes, the dataset reads, training and evaluation use.

One sample is one ego frame at 2 Hz. Frames (see README "Conventions"): world = right-handed,
x east, y north, yaw counter-clockwise from +x; ego = rear-axle centre, x forward, y left, at the
sample's time. Arrays are numpy, float64 unless noted. Feature builders (model inputs) must not
read the ground-truth fields marked [GT].

Shapes use: P = route points, K = maneuvers, O = objects, H = ego history frames (4 past +
now = 5), T = future poses (8 at 0.5 s), L = lane polylines near the ego, Q = polygon points.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from sng.enums import LightState

FUTURE_POSES = 8          # [-] expert future poses, as NAVSIM
FUTURE_DT_S = 0.5         # [s] spacing of future poses
HISTORY_FRAMES = 5        # [-] 4 past frames + now
SAMPLE_RATE_HZ = 2.0      # [Hz]

MAP_ID_HEX_CHARS = 16      # [-] hex digits of sha256 in a map's content-hash id (Sample.map_id)
MAP_ID_PATTERN = re.compile(f"[0-9a-f]{{{MAP_ID_HEX_CHARS}}}")

# Column layout of Sample.objects
(OBJ_X, OBJ_Y, OBJ_YAW, OBJ_LENGTH, OBJ_WIDTH, OBJ_HEIGHT, OBJ_VX, OBJ_VY, OBJ_CLASS,
 OBJ_ID) = range(10)
OBJECT_COLUMNS = 10
# Sample.traffic_lights state column (0 red, 1 yellow, 2 green) -> traffic_light_t.STATE_*
LIGHT_STATE_CODES = {0: int(LightState.RED), 1: int(LightState.YELLOW), 2: int(LightState.GREEN)}


def light_observations(traffic_lights: np.ndarray) -> np.ndarray:
    """A sample's ``traffic_lights`` (n, 3) [x, y, state 0/1/2] as the feature builder's light
    input: (n, 3) [x, y, traffic_light_t.STATE_*] (a state outside 0..2 -> STATE_UNKNOWN)."""
    rows = np.asarray(traffic_lights, np.float64).reshape(-1, 3)
    out = rows.copy()
    out[:, 2] = [LIGHT_STATE_CODES.get(int(c), int(LightState.UNKNOWN)) for c in rows[:, 2]]
    return out


# Column layout of Sample.maneuvers (values are sng.maneuver_t constants)
MAN_S, MAN_ACTION, MAN_HINT, MAN_EXIT = range(4)
# Scenario tags (Sample.tags holds a subset). The last five came with the junction recipe
# (sng.world.scene): recovery = the ego displaced from the expert's pose, the future its way back;
# red_light = a red/yellow light on the route ahead within stopping range (or stopped for it);
# queue = a slow or standing vehicle ahead in the ego's path within 30 m; roundabout_yield =
# giving way to ring traffic at a roundabout entry; free_flow = >= 85 % of the lane's limit with
# no vehicle ahead within 3 s. on_policy = the state a planner reached driving in closed loop,
# labelled by the expert from there (sng.eval.onpolicy; DAgger data).
TAGS = ("turn", "roundabout", "early_lane_change", "merge", "overtake", "emergency_brake",
        "give_way", "traffic_light", "straight", "highway", "recovery", "red_light", "queue",
        "roundabout_yield", "free_flow", "on_policy")
# The maneuver a sample is about (Sample.maneuver_tag): the route's next maneuver while it lies
# within reach (sng.world.scene.maneuver_tag), else plain lane following
MANEUVER_TAGS = ("turn_left", "turn_right", "roundabout", "straight_junction", "keep_lane",
                 "highway", "lane_follow")


@dataclass
class Sample:
    # identity
    scene_id: str                 # unique scene (map + route + seed)
    map_name: str                 # map the scene was generated on (splits never share maps)
    t: float                      # [s] simulation time of this frame
    # sensors (feature side)
    image_front: bytes            # JPEG bytes of the front camera (RGB content)
    camera_front: np.ndarray      # (3, 3) intrinsics K, then mounting in extra fields below
    # (4, 4) camera-from-ego transform (camera: x right, y down, z forward)
    camera_front_extrinsics: np.ndarray
    # ego (feature side)
    ego_pose: np.ndarray          # (3,) world x [m], y [m], yaw [rad] of the rear axle
    ego_state: np.ndarray         # (4,) vx, vy [m/s], ax, ay [m/s^2], ego frame
    ego_history: np.ndarray       # (H, 7) past..now: x, y, yaw in the ego frame now, vx, vy, ax, ay
    yaw_rate: float               # [rad/s]
    # navigation (feature side): raw, so any SNG configuration can be computed later
    route_xy: np.ndarray          # (P, 2) world-frame lane-level route centerline, driving order
    maneuvers: np.ndarray         # (K, 4) s [m], action, hint, roundabout exit (MAN_* columns)
    command: int                  # NAVSIM driving command (sng_t.COMMAND_*), from the SNG core
    # ground truth [GT]
    future: np.ndarray            # (T, 3) expert x, y, yaw in the ego frame, t = 0.5..4 s  [GT]
    objects: np.ndarray           # (O, 10) world-frame boxes now (OBJ_* columns)
    objects_future: np.ndarray    # (O, T, 3) world x, y, yaw per object at 0.5..4 s (NaN if gone)
    drivable_area: list[np.ndarray]  # polygons (Q, 2) world frame: lanes + junctions nearby
    lanes: list[np.ndarray]       # (L) lane centerlines (n, 2) world frame near the ego
    lane_ids: list[str]           # SUMO lane id of each entry of lanes
    traffic_lights: np.ndarray    # (n, 3) stop line world x, y + state (0 red, 1 yellow, 2 green)
    route_s: float                # [m] ego arc length on the route at this frame
    tags: list[str] = field(default_factory=list)  # subset of TAGS
    image_rear: bytes | None = None  # JPEG bytes of the rear camera, when rendered
    # Optional fields (None / "" / NaN in shards written before they existed; those still load).
    # The narrow front camera (sng.world.camera.FRONT_NARROW_CAMERA), same conventions as front
    image_front_narrow: bytes | None = None               # JPEG bytes (RGB content)
    camera_front_narrow: np.ndarray | None = None         # (3, 3) intrinsics K
    camera_front_narrow_extrinsics: np.ndarray | None = None  # (4, 4) camera-from-ego
    # the route's next maneuver: the one being driven through (until its junction / the ring is
    # left) or the first one ahead; None when no maneuver is left on the route
    maneuver_tag: str = ""                    # one of MANEUVER_TAGS ("" in older shards)
    next_maneuver: np.ndarray | None = None   # (4,) s, action, hint, exit (MAN_* columns)
    next_maneuver_distance_m: float = float("nan")  # [m] its s - route_s (< 0: inside it)
    # recovery samples: (2,) lateral [m, left > 0] and heading [rad, ccw > 0] displacement of the
    # ego from the expert's pose at this frame; None for the expert's own pose  [GT]
    recovery_offset: np.ndarray | None = None
    # What the sample is scored against (dataset format 2; "" / None in shards of format 1): the
    # content-hash id of the map it was recorded on, the SUMO network in the dataset's maps/
    # (sng.world.maps.map_id; resolved by sng.world.dataset.map_file), and the speed limit of the
    # ego's lane, the route's lane at route_s (sng.world.scene.route_speed_limit_mps, as in the
    # closed loop; the reference planner's target speeds)
    map_id: str = ""
    speed_limit_mps: float | None = None

    def __post_init__(self) -> None:
        def check(name: str, arr: np.ndarray, shape: tuple) -> None:
            a = np.asarray(arr)
            if a.ndim != len(shape) or any(s is not None and s != d
                                           for s, d in zip(shape, a.shape)):
                raise ValueError(f"Sample.{name}: expected shape {shape}, got {a.shape}")
            if a.dtype.kind == "f" and name != "objects_future" and not np.all(np.isfinite(a)):
                raise ValueError(f"Sample.{name}: contains NaN or inf")

        check("ego_pose", self.ego_pose, (3,))
        check("ego_state", self.ego_state, (4,))
        check("ego_history", self.ego_history, (HISTORY_FRAMES, 7))
        check("route_xy", self.route_xy, (None, 2))
        check("maneuvers", self.maneuvers, (None, 4))
        check("future", self.future, (FUTURE_POSES, 3))
        check("objects", self.objects, (None, OBJECT_COLUMNS))
        check("objects_future", self.objects_future, (len(self.objects), FUTURE_POSES, 3))
        check("camera_front", self.camera_front, (3, 3))
        check("camera_front_extrinsics", self.camera_front_extrinsics, (4, 4))
        for name, shape in (("camera_front_narrow", (3, 3)),
                            ("camera_front_narrow_extrinsics", (4, 4)),
                            ("next_maneuver", (4,)), ("recovery_offset", (2,))):
            if getattr(self, name) is not None:
                check(name, getattr(self, name), shape)
        if self.maneuver_tag and self.maneuver_tag not in MANEUVER_TAGS:
            raise ValueError(f"Sample.maneuver_tag: unknown {self.maneuver_tag!r}; known: "
                             f"{MANEUVER_TAGS}")
        if (self.image_front_narrow is None) != (self.camera_front_narrow is None):
            raise ValueError("Sample.image_front_narrow and camera_front_narrow: both or neither")
        if self.map_id and not MAP_ID_PATTERN.fullmatch(self.map_id):
            raise ValueError(f"Sample.map_id: expected {MAP_ID_HEX_CHARS} lowercase hex digits "
                             f"(sng.world.maps.map_id), got {self.map_id!r}")
        if self.speed_limit_mps is not None and not (math.isfinite(self.speed_limit_mps)
                                                     and self.speed_limit_mps > 0):
            raise ValueError(f"Sample.speed_limit_mps: must be finite and > 0, got "
                             f"{self.speed_limit_mps}")
        unknown = set(self.tags) - set(TAGS)
        if unknown:
            raise ValueError(f"Sample.tags: unknown tags {sorted(unknown)}; known: {TAGS}")
