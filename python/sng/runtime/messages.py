"""numpy <-> LCM messages for the planner's inputs and outputs (frames as in lcm_types/*.lcm)."""

from __future__ import annotations

import cv2
import numpy as np

import sng
from sng import sample as S
from sng.geometry import ego_to_world


def ego_state_msg(utime: int, x: float, y: float, yaw: float, vx: float, vy: float = 0.0,
                  ax: float = 0.0, ay: float = 0.0, yaw_rate: float = 0.0):
    """An ego_state_t (rear axle, world frame pose, ego frame velocities)."""
    m = sng.ego_state_t()
    m.utime, m.x, m.y, m.yaw = int(utime), float(x), float(y), float(yaw)
    m.vx, m.vy, m.ax, m.ay, m.yaw_rate = float(vx), float(vy), float(ax), float(ay), float(yaw_rate)
    return m


def route_msg(utime: int, route_id: int, xy: np.ndarray, maneuvers: np.ndarray,
              destination_s: float | None = None):
    """A route_t from world points (P, 2) and maneuvers (K, 4) in sng.sample MAN_* columns."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    man = np.asarray(maneuvers, dtype=float).reshape(-1, 4)
    m = sng.route_t()
    m.utime, m.route_id = int(utime), int(route_id)
    m.num_points = len(xy)
    m.x, m.y = [float(v) for v in xy[:, 0]], [float(v) for v in xy[:, 1]]
    if destination_s is None:
        destination_s = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))) if len(xy) else 0
    m.destination_s = float(destination_s)
    for s, action, hint, exit_number in man:
        mv = sng.maneuver_t()
        mv.s, mv.action, mv.hint = float(s), int(action), int(hint)
        mv.roundabout_exit = int(exit_number)
        m.maneuvers.append(mv)
    m.num_maneuvers = len(m.maneuvers)
    return m


def image_msg(utime: int, rgb: np.ndarray | None = None, jpeg: bytes | None = None,
              camera_name: str = "front", quality: int = 90):
    """An image_t: JPEG bytes as given, or an (H, W, 3) uint8 RGB array encoded to JPEG."""
    m = sng.image_t()
    m.utime, m.camera_name, m.encoding = int(utime), camera_name, sng.image_t.ENCODING_JPEG
    if jpeg is None:
        if rgb is None:
            raise ValueError("image_msg: give rgb or jpeg")
        ok, buf = cv2.imencode(".jpg", cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR),
                               [cv2.IMWRITE_JPEG_QUALITY, quality])
        if not ok:
            raise ValueError("image_msg: JPEG encoding failed")
        jpeg = buf.tobytes()
        m.height, m.width = rgb.shape[:2]
    else:
        img = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
        if img is None:
            raise ValueError("image_msg: jpeg bytes do not decode")
        m.height, m.width = img.shape[:2]
    m.data = jpeg
    m.size = len(jpeg)
    return m


def objects_msg(utime: int, objects: np.ndarray):
    """An object_list_t from (O, 10) boxes in sng.sample OBJ_* columns."""
    arr = np.asarray(objects, dtype=float).reshape(-1, S.OBJECT_COLUMNS)
    m = sng.object_list_t()
    m.utime = int(utime)
    for row in arr:
        o = sng.object_t()
        o.id, o.object_class = int(row[S.OBJ_ID]), int(row[S.OBJ_CLASS])
        o.x, o.y, o.yaw = float(row[S.OBJ_X]), float(row[S.OBJ_Y]), float(row[S.OBJ_YAW])
        o.length, o.width, o.height = (float(row[S.OBJ_LENGTH]), float(row[S.OBJ_WIDTH]),
                                       float(row[S.OBJ_HEIGHT]))
        o.vx, o.vy = float(row[S.OBJ_VX]), float(row[S.OBJ_VY])
        m.objects.append(o)
    m.num_objects = len(m.objects)
    return m


def trajectory_poses(msg) -> np.ndarray:
    """(T, 4) ego-frame x, y, yaw, t of a trajectory_t."""
    return np.array([msg.x, msg.y, msg.yaw, msg.t], dtype=float).T.reshape(-1, 4)


def trajectory_world(msg) -> np.ndarray:
    """(T, 4) world-frame x, y, yaw, t of a trajectory_t (via its origin_*)."""
    p = trajectory_poses(msg)
    out = p.copy()
    out[:, :3] = ego_to_world(p[:, :3], np.array([msg.origin_x, msg.origin_y, msg.origin_yaw]))
    return out


# Who drove a trajectory_t (cpp/runtime/planner_types.h Driver): the status and the first word of
# the reason ("guard: ...", "brake: ..." with STATUS_FALLBACK_BRAKE).
DRIVERS = ("model", "guard", "brake", "none")


def driver(msg) -> str:
    """"model", "guard", "brake" or "none" (not valid: nothing to execute) of a trajectory_t."""
    if not msg.valid:
        return "none"
    if msg.status == sng.trajectory_t.STATUS_OK:
        return "model"
    if msg.status == sng.trajectory_t.STATUS_FALLBACK_BRAKE:
        return "guard" if msg.reason.startswith("guard: ") else "brake"
    return "none"


def reason_kind(reason: str) -> str:
    """The kind of a trajectory_t reason, for counting: its first clause up to a ':' or a number
    ("guard: model plan collides with object 9 at t=2.0 s; ..." -> "guard: model plan collides
    with object"); an invalid plan's reason up to its first ': ' ("ego is off the route:
    lateral offset 6.2 m" -> "ego is off the route")."""
    head, _, rest = reason.partition(": ")
    if head in ("guard", "brake") and rest:
        clause = rest.split(";")[0].split(":")[0]
        digit = next((i for i, c in enumerate(clause) if c.isdigit()), len(clause))
        return head + ": " + " ".join(clause[:digit].split())[:60]
    return head
