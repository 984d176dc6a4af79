"""``sng-log video``: one frame per planned trajectory: the bird's-eye view (the world's
``render_bev`` over a raster of the logged route) beside the logged camera image with the plan
(yellow) and the navigation path of the node's sng_t (cyan) projected into it through the world's
pinhole camera (``sng.world.camera``), composed as the demo composes its frames
(``sng.runtime.demo.composite``). OpenCV VideoWriter: mp4 (mp4v), else MJPG avi."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import cv2
import numpy as np

import sng
from sng import sample as S
from sng.log.reader import Log
from sng.runtime import messages
from sng.world.camera import FRONT_CAMERA, Camera
from sng.world.render import ASPHALT, GRASS, MAX_RASTER_PX

LANE_WIDTH_M = 3.5   # [m] width of the road drawn along the route
PLAN_RGB = (255, 220, 0)  # yellow, as the plan in the bird's-eye view
NAV_RGB = (0, 220, 255)   # cyan


class RouteRaster:
    """A top-down raster (north up) of the route's road, with the interface render_bev uses
    (``image`` BGR, ``world_from_px()``), for logs that do not say which map they were on."""

    def __init__(self, polylines: list[np.ndarray], extra_xy: np.ndarray | None = None,
                 px_per_m: float = 5.0, margin_m: float = 60.0):
        pts = [p for p in polylines if len(p)] + ([extra_xy] if extra_xy is not None
                                                   and len(extra_xy) else [])
        allp = np.concatenate(pts) if pts else np.zeros((1, 2))
        allp = allp[np.all(np.isfinite(allp), axis=1)]
        if not len(allp):
            allp = np.zeros((1, 2))
        x0, y0 = allp.min(0) - margin_m
        x1, y1 = allp.max(0) + margin_m
        px_per_m = min(px_per_m, MAX_RASTER_PX / max(x1 - x0, y1 - y0))
        self.res, self.x0, self.y1 = px_per_m, float(x0), float(y1)
        w, h = math.ceil((x1 - x0) * px_per_m), math.ceil((y1 - y0) * px_per_m)
        self.image = np.empty((max(h, 1), max(w, 1), 3), np.uint8)
        self.image[:] = GRASS
        thick = max(1, round(LANE_WIDTH_M * px_per_m))
        for p in polylines:
            if len(p) > 1:
                q = np.round(self.to_px(p) * 16).astype(np.int32)
                cv2.polylines(self.image, [q], False, ASPHALT, thick, cv2.LINE_AA, 4)

    def to_px(self, p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=np.float64)
        return np.stack([(p[..., 0] - self.x0) * self.res, (self.y1 - p[..., 1]) * self.res], -1)

    def world_from_px(self) -> np.ndarray:
        return np.array([[1 / self.res, 0.0, self.x0], [0.0, -1 / self.res, self.y1],
                         [0.0, 0.0, 1.0]])


def decode_image(msg) -> np.ndarray | None:
    """RGB uint8 (H, W, 3) of an image_t, None when it does not decode."""
    data = np.frombuffer(bytes(msg.data), np.uint8)
    enc = int(msg.encoding)
    if enc in (sng.image_t.ENCODING_JPEG, sng.image_t.ENCODING_PNG):
        bgr = cv2.imdecode(data, cv2.IMREAD_COLOR)
        return None if bgr is None else cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    if enc in (sng.image_t.ENCODING_RGB8, sng.image_t.ENCODING_BGR8):
        if data.size != msg.width * msg.height * 3:
            return None
        img = data.reshape(msg.height, msg.width, 3)
        return img.copy() if enc == sng.image_t.ENCODING_RGB8 else img[..., ::-1].copy()
    return None


def camera_for(img: np.ndarray, hfov_deg: float | None) -> Camera:
    """The world's front camera at the image's size (and `hfov_deg` when given)."""
    h, w = img.shape[:2]
    return Camera(name="front", width=w, height=h, hfov_deg=hfov_deg or FRONT_CAMERA.hfov_deg,
                  x=FRONT_CAMERA.x, y=FRONT_CAMERA.y, z=FRONT_CAMERA.z, yaw=FRONT_CAMERA.yaw,
                  pitch=FRONT_CAMERA.pitch)


def draw_path(img: np.ndarray, cam: Camera, xy_ego: np.ndarray, rgb: tuple[int, int, int],
              thickness: int = 2) -> int:
    """Draws ego-frame ground points (N, 2) as a polyline on the RGB image; returns how many
    points were in front of the camera."""
    if len(xy_ego) == 0:
        return 0
    pts = np.concatenate([xy_ego, np.zeros((len(xy_ego), 1))], 1)
    uv, z = cam.project_ego(pts)
    ok = (z > 0.5) & np.all(np.isfinite(uv), axis=1) & (np.abs(uv) < 1e5).all(axis=1)
    if ok.sum() >= 2:
        cv2.polylines(img, [np.round(uv[ok] * 16).astype(np.int32)], False, rgb, thickness,
                      cv2.LINE_AA, 4)
    for p in uv[ok]:
        cv2.circle(img, (int(p[0]), int(p[1])), thickness + 1, rgb, -1, cv2.LINE_AA)
    return int(ok.sum())


def _latest(items: list[tuple[int, object]], times: np.ndarray, t_us: int):
    k = int(np.searchsorted(times, t_us, side="right")) - 1
    return items[k][1] if k >= 0 else None


def _objects_array(msg) -> np.ndarray:
    if msg is None:
        return np.zeros((0, S.OBJECT_COLUMNS))
    rows = []
    for o in msg.objects:
        r = np.zeros(S.OBJECT_COLUMNS)
        r[[S.OBJ_X, S.OBJ_Y, S.OBJ_YAW, S.OBJ_LENGTH, S.OBJ_WIDTH, S.OBJ_HEIGHT, S.OBJ_VX,
           S.OBJ_VY, S.OBJ_CLASS, S.OBJ_ID]] = [o.x, o.y, o.yaw, o.length, o.width, o.height,
                                                 o.vx, o.vy, o.object_class, o.id]
        rows.append(r)
    arr = np.array(rows).reshape(-1, S.OBJECT_COLUMNS)
    return arr[np.all(np.isfinite(arr), axis=1)]


def frames(log: Log, hfov_deg: float | None = None, max_frames: int | None = None):
    """Yields one RGB frame per trajectory_t of the log."""
    from sng.runtime.demo import FrameView, composite

    trajs = log.messages.get("trajectory", [])
    if max_frames is not None:
        trajs = trajs[:max_frames]
    by_role = {r: log.messages.get(r, []) for r in ("ego_state", "route", "image", "objects")}
    times = {r: np.array([t for t, _ in v], dtype=np.int64) for r, v in by_role.items()}
    ego_by_utime = {int(m.utime): m for _, m in by_role["ego_state"]}
    sng_by_utime = {int(m.ego_state_utime): m for _, m in log.messages.get("sng", [])}
    routes = [np.stack([m.x, m.y], 1) for _, m in by_role["route"] if m.num_points > 1]
    egos = np.array([[m.x, m.y] for _, m in by_role["ego_state"]]).reshape(-1, 2)
    uniq = list({r.tobytes(): r for r in routes}.values())[:20]
    raster = RouteRaster(uniq, egos)
    blank = None
    for t_us, tr in trajs:
        ego = ego_by_utime.get(int(tr.ego_state_utime)) or _latest(by_role["ego_state"],
                                                                     times["ego_state"], t_us)
        pose = (np.array([ego.x, ego.y, ego.yaw]) if ego is not None
                else np.array([tr.origin_x, tr.origin_y, tr.origin_yaw]))
        if not np.all(np.isfinite(pose)):
            pose = np.zeros(3)
        route = _latest(by_role["route"], times["route"], t_us)
        img_msg = _latest(by_role["image"], times["image"], t_us)
        img = decode_image(img_msg) if img_msg is not None else None
        sng_msg = sng_by_utime.get(int(tr.ego_state_utime))
        plan = np.stack([tr.x, tr.y], 1).reshape(-1, 2) if tr.num_poses else np.zeros((0, 2))
        plan_world = np.zeros((0, 2))
        if tr.num_poses:
            c, s = math.cos(tr.origin_yaw), math.sin(tr.origin_yaw)
            plan_world = np.stack([tr.origin_x + c * plan[:, 0] - s * plan[:, 1],
                                   tr.origin_y + s * plan[:, 0] + c * plan[:, 1]], 1)
        if img is not None:
            blank = img
            cam = camera_for(img, hfov_deg)
            if sng_msg is not None and sng_msg.valid and sng_msg.num_points:
                nav = np.stack([sng_msg.x, sng_msg.y], 1)
                mask = np.asarray(sng_msg.mask, bool)
                draw_path(img, cam, np.concatenate([[[0.0, 0.0]], nav[mask]]), NAV_RGB)
            if tr.num_poses:
                draw_path(img, cam, np.concatenate([[[0.0, 0.0]], plan]), PLAN_RGB, 2)
        else:  # no image yet, or one that does not decode: black, the size of the last one
            img = np.zeros(blank.shape if blank is not None else (256, 512, 3), np.uint8)
        obs = FrameView(
            t_s=log.rel_s(t_us), ego_pose=pose,
            speed_mps=float(ego.vx) if ego is not None else math.nan,
            objects=_objects_array(_latest(by_role["objects"], times["objects"], t_us)),
            route_xy=(np.stack([route.x, route.y], 1) if route is not None and route.num_points
                      else None),
            image_front=img)
        text = sng_msg.text if sng_msg is not None else ""
        if tr.reason and not tr.valid:
            text = tr.reason
        who = messages.driver(tr)
        yield composite(raster, obs, plan_world, text, int(tr.status), bool(tr.valid), who,
                        tr.reason if who in ("guard", "brake") else "")


def write_video(log: Log, out: str | Path, fps: float | None = None,
                hfov_deg: float | None = None, max_frames: int | None = None) -> tuple[Path, int]:
    """Writes the frames to `out` (.mp4; a .avi beside it where mp4 cannot be written); returns
    the path and the number of frames. `fps` defaults to the trajectories' rate."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    trajs = log.messages.get("trajectory", [])
    if not trajs:
        raise ValueError(f"{log.path}: no trajectory_t in the log: nothing to show")
    if fps is None:
        span = (trajs[-1][0] - trajs[0][0]) * 1e-6
        fps = min(30.0, max(1.0, (len(trajs) - 1) / span)) if span > 0 else 10.0
    gen = frames(log, hfov_deg, max_frames)
    first = next(gen)
    size = (first.shape[1], first.shape[0])
    for path, fourcc in ((out.with_suffix(".mp4"), "mp4v"), (out.with_suffix(".avi"), "MJPG")):
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), fps, size)
        if writer.isOpened():
            break
    else:
        raise RuntimeError("OpenCV cannot write mp4v or MJPG video here")
    n = 0
    for f in itertools.chain([first], gen):
        if (f.shape[1], f.shape[0]) != size:  # the camera changed size: VideoWriter would drop it
            f = cv2.resize(f, size, interpolation=cv2.INTER_AREA)
        writer.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
        n += 1
    writer.release()
    return path, n
