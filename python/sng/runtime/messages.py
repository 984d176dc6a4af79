"""numpy <-> LCM messages for the planner's inputs and outputs (frames as in lcm_types/*.lcm),
and ``InputPublisher``: the one way an Observation becomes the node's input messages (the
runtime ClosedLoop and the evaluation's CppPlanner both publish through it)."""

from __future__ import annotations

import math

import cv2
import numpy as np

import sng
from sng import sample as S
from sng.geometry import ego_to_world

#: The node's input channels by role (cpp/runtime/planner_params.h channel_* defaults); "image"
#: is the front camera, another camera of Observation.images named NAME goes out on CAMERA_<NAME>.
INPUT_CHANNELS = {"ego_state": "EGO_STATE", "route": "ROUTE", "objects": "OBJECTS",
                  "traffic_lights": "TRAFFIC_LIGHTS", "image": "CAMERA_FRONT",
                  "route_lanes": "ROUTE_LANES"}
#: [m] stop-line length of one lit lane (one SUMO lane: sng.world.maps.LANE_WIDTH_M)
STOP_LINE_WIDTH_M = 3.2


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


def route_lanes_msg(utime: int, route_id: int, rows: np.ndarray):
    """A route_lanes_t of route `route_id` from (K, 4) rows [s0, s1, left_offset_m,
    right_offset_m] (Scene.route_lanes)."""
    arr = np.asarray(rows, dtype=float).reshape(-1, 4)
    m = sng.route_lanes_t()
    m.utime, m.route_id, m.num_pieces = int(utime), int(route_id), len(arr)
    m.s0, m.s1 = [float(v) for v in arr[:, 0]], [float(v) for v in arr[:, 1]]
    m.left_offset_m, m.right_offset_m = [float(v) for v in arr[:, 2]], [float(v) for v in arr[:, 3]]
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


def traffic_lights_msg(utime: int, lights: list[tuple[int, int, float, float, float, float]]):
    """A traffic_light_list_t from (id, STATE_*, x, y, yaw, width) rows (world frame)."""
    m = sng.traffic_light_list_t()
    m.utime = int(utime)
    for light_id, state, x, y, yaw, width in lights:
        tl = sng.traffic_light_t()
        tl.id, tl.state = int(light_id), int(state)
        tl.x, tl.y, tl.yaw, tl.width = float(x), float(y), float(yaw), float(width)
        m.lights.append(tl)
    m.num_lights = len(m.lights)
    return m


def stop_line_yaw(x: float, y: float, lanes: list[np.ndarray], tol_m: float = 1.0) -> float | None:
    """[rad] direction of the lane that ends at (x, y) (a lit lane's stop line is its end point,
    sng.world.sim.traffic_lights_near), from its last segment; None when no lane ends within
    tol_m of it."""
    best, best_d = None, tol_m
    for lane in lanes:
        if len(lane) < 2:
            continue
        d = math.hypot(lane[-1, 0] - x, lane[-1, 1] - y)
        if d <= best_d:
            dx, dy = lane[-1, 0] - lane[-2, 0], lane[-1, 1] - lane[-2, 1]
            if dx or dy:
                best, best_d = math.atan2(dy, dx), d
    return best


class InputPublisher:
    """Publishes what the node reads of an Observation: the route (and the lanes beside it,
    route_lanes_t, when the scene knows them: ``scene.route_lanes``), the object list, the traffic
    lights, the cameras of ``observation.images`` (JPEG encoded), then the ego state, all with
    one utime. ``noise`` (sng.runtime.input_noise.NoisyInputs) perturbs them as a real car's
    inputs are; ``fallback_image`` (an image_t) goes out as the front camera when the
    observation has none. Traffic lights: one traffic_light_t per row of
    ``scene.traffic_lights`` (a lit lane's stop line), its direction from the lane of
    ``scene.lanes`` that ends there (a light with no such lane is left out), STOP_LINE_WIDTH_M
    long, with an id stable for the publisher's life (one per stop-line position)."""

    def __init__(self, lc, channels: dict[str, str] | None = None, noise=None,
                 fallback_image=None) -> None:
        self.lc = lc
        self.ch = {**INPUT_CHANNELS, **(channels or {})}
        self.noise = noise
        self.fallback_image = fallback_image
        self._light_ids: dict[tuple[float, float], int] = {}
        self._jpeg: dict[str, tuple[np.ndarray, object]] = {}  # camera -> (frame, its image_t)

    def lights(self, scene) -> list[tuple[int, int, float, float, float, float]]:
        """(id, STATE_*, x, y, yaw, width) of the scene's lights (noise: missed ones left out)."""
        rows = np.asarray(scene.traffic_lights, float).reshape(-1, 3)
        if self.noise is not None:
            rows = self.noise.traffic_lights(rows)
        out = []
        for x, y, state in rows:
            yaw = stop_line_yaw(x, y, scene.lanes)
            if yaw is None:
                continue
            key = (round(float(x), 1), round(float(y), 1))
            light_id = self._light_ids.setdefault(key, len(self._light_ids) + 1)
            out.append((light_id, S.LIGHT_STATE_CODES.get(int(state),
                                                          sng.traffic_light_t.STATE_UNKNOWN),
                        x, y, yaw, STOP_LINE_WIDTH_M))
        return out

    def image(self, utime: int, camera: str, image):
        """An image_t at `utime` of a rendered RGB frame (JPEG encoded once per frame object: a
        fixed picture is encoded once), of JPEG bytes as they are, or of an image_t's data."""
        if isinstance(image, bytes):
            return image_msg(utime, jpeg=image, camera_name=camera)
        if isinstance(image, np.ndarray):
            held = self._jpeg.get(camera)
            if held is None or held[0] is not image:
                held = (image, image_msg(utime, rgb=image, camera_name=camera))
                self._jpeg[camera] = held  # holds the frame: its id cannot be reused meanwhile
            image = held[1]
        m = sng.image_t()
        m.utime, m.camera_name, m.encoding = int(utime), image.camera_name, image.encoding
        m.width, m.height, m.data, m.size = image.width, image.height, image.data, image.size
        return m

    def _send(self, channel: str, msg) -> None:
        """Publishes msg, or (noise) loses it or sends the previous one on the channel instead."""
        noisy = self.noise
        if noisy is None:
            self.lc.publish(channel, msg.encode())
            return
        prev = noisy.previous.get(channel)
        noisy.previous[channel] = msg
        if noisy.dropped():
            return
        if prev is not None and noisy.late():
            msg = prev
        self.lc.publish(channel, msg.encode())

    def publish(self, utime: int, observation, route) -> bool:
        """The observation's messages at `utime` [us], `route` (a route_t) first and the ego
        state last. False when the noise lost the ego state (no plan this cycle)."""
        scene, images = observation.scene, observation.images
        self.lc.publish(self.ch["route"], route.encode())
        if getattr(scene, "route_lanes", None) is not None:
            self.lc.publish(self.ch["route_lanes"],
                            route_lanes_msg(utime, route.route_id, scene.route_lanes).encode())
        objects = scene.objects if self.noise is None else self.noise.objects(scene.objects)
        self._send(self.ch["objects"], objects_msg(utime, objects))
        self._send(self.ch["traffic_lights"], traffic_lights_msg(utime, self.lights(scene)))
        cameras = dict(images)
        if cameras.get("front") is None and self.fallback_image is not None:
            cameras["front"] = self.fallback_image
        for camera, image in cameras.items():
            if image is not None:
                channel = self.ch["image"] if camera == "front" else f"CAMERA_{camera.upper()}"
                self._send(channel, self.image(utime, camera, image))
        pose = np.asarray(scene.ego_pose, float)
        vx, vy, ax, ay = (float(v) for v in scene.ego_state)
        if self.noise is not None:
            pose, vx = self.noise.ego(utime * 1e-6, pose, vx)
            if self.noise.dropped():
                return False
        x, y, yaw = pose
        self.lc.publish(self.ch["ego_state"],
                        ego_state_msg(utime, x, y, yaw, vx, vy, ax, ay).encode())
        return True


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
