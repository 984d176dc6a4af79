"""OpenCV rendering of the world: a map raster, pinhole camera frames, a bird's-eye raster.

The road surface (asphalt, junction areas, solid and dashed lane markings, stop lines) is drawn
once per map into a top-down raster. A camera frame warps that raster onto the image with the
ground-plane homography (one ``cv2.warpPerspective``), paints the sky above the horizon, then
draws vehicles as shaded 3D boxes (painter's order) and traffic lights in their current state.
Everything is deterministic: no randomness, colours derive from object ids.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from sng.vehicle import EGO
from sng.world.camera import Camera
from sng.world.network import RoadNetwork

# colours, BGR (images are converted to RGB at the end)
GRASS = (70, 120, 80)
ASPHALT = (92, 92, 96)
JUNCTION = (100, 100, 104)
MARK_WHITE = (235, 235, 235)
MARK_YELLOW = (40, 200, 230)
SKY_TOP = np.array([235, 190, 140], dtype=np.float32)
SKY_HORIZON = np.array([245, 225, 205], dtype=np.float32)
LIGHT_BGR = {0: (40, 40, 230), 1: (40, 210, 240), 2: (60, 220, 60)}
MAX_RASTER_PX = 6000
DASH_M, GAP_M = 3.0, 6.0  # [m] dashed lane marking


def _offset(line: np.ndarray, d: float) -> np.ndarray:
    """Polyline shifted left by d metres (right if negative)."""
    t = np.gradient(line, axis=0)
    n = np.linalg.norm(t, axis=1, keepdims=True)
    t = t / np.maximum(n, 1e-9)
    return line + d * np.stack([-t[:, 1], t[:, 0]], axis=1)


def _dashes(line: np.ndarray) -> list[np.ndarray]:
    seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    out = []
    a = 1.0
    while a < s[-1] - 1.0:
        b = min(a + DASH_M, s[-1])
        ts = np.linspace(a, b, 4)
        out.append(np.stack([np.interp(ts, s, line[:, 0]), np.interp(ts, s, line[:, 1])], 1))
        a += DASH_M + GAP_M
    return out


class TopDownRaster:
    """A north-up raster of the ground: ``image`` (H, W, 3) BGR, ``res`` pixels per metre, the
    top-left corner of pixel (0, 0) at world (``x0``, ``y1``). The one interface the camera and
    the bird's-eye renderers read (``world_from_px``); ``to_px`` draws into it."""

    def __init__(self, image: np.ndarray, res: float, x0: float, y1: float) -> None:
        if not (math.isfinite(res) and res > 0):
            raise ValueError(f"TopDownRaster.res: must be finite and > 0 px/m, got {res}")
        if not (math.isfinite(x0) and math.isfinite(y1)):
            raise ValueError(f"TopDownRaster: corner must be finite, got ({x0}, {y1})")
        self.image, self.res, self.x0, self.y1 = image, float(res), float(x0), float(y1)

    @staticmethod
    def blank(x0: float, y0: float, x1: float, y1: float, px_per_m: float,
              fill: tuple[int, int, int]) -> TopDownRaster:
        """A raster of the box [x0, x1] x [y0, y1] filled with ``fill``, at ``px_per_m`` (less
        where the box would exceed MAX_RASTER_PX pixels across), at least 1 x 1 pixels."""
        px_per_m = min(px_per_m, MAX_RASTER_PX / max(x1 - x0, y1 - y0, 1e-9))
        w, h = math.ceil((x1 - x0) * px_per_m), math.ceil((y1 - y0) * px_per_m)
        image = np.empty((max(h, 1), max(w, 1), 3), np.uint8)
        image[:] = fill
        return TopDownRaster(image, px_per_m, x0, y1)

    def to_px(self, p: np.ndarray) -> np.ndarray:
        """(..., 2) world x, y [m] -> (..., 2) pixel column, row (sub-pixel)."""
        p = np.asarray(p, dtype=np.float64)
        return np.stack([(p[..., 0] - self.x0) * self.res, (self.y1 - p[..., 1]) * self.res], -1)

    def world_from_px(self) -> np.ndarray:
        """(3, 3) homogeneous transform from pixel (column, row) to world (x, y)."""
        return np.array([[1 / self.res, 0.0, self.x0], [0.0, -1 / self.res, self.y1],
                         [0.0, 0.0, 1.0]])


class MapRaster(TopDownRaster):
    """Top-down raster of a whole map (north up): asphalt, junctions, markings."""

    def __init__(self, rn: RoadNetwork, px_per_m: float = 5.0, margin_m: float = 40.0):
        x0, y0, x1, y1 = rn.bbox
        base = TopDownRaster.blank(x0 - margin_m, y0 - margin_m, x1 + margin_m, y1 + margin_m,
                                   px_per_m, GRASS)
        super().__init__(base.image, base.res, base.x0, base.y1)
        img, px_per_m = self.image, self.res
        sh = 4  # fixed-point bits for sub-pixel drawing
        def px(p: np.ndarray) -> np.ndarray:
            return np.round(self.to_px(p) * (1 << sh)).astype(np.int32)
        lanes = [g for g in rn.lanes.values()]
        polys = []
        for g in lanes:
            if len(g.shape) < 2:
                continue
            left, right = _offset(g.shape, g.width / 2), _offset(g.shape, -g.width / 2)
            polys.append(px(np.concatenate([left, right[::-1]])))
        cv2.fillPoly(img, polys, ASPHALT, cv2.LINE_AA, sh)
        cv2.fillPoly(img, [px(j) for j in rn.junction_shapes], JUNCTION, cv2.LINE_AA, sh)
        thick = max(1, int(round(0.15 * px_per_m)))
        solid, solid_y, dashed, stops = [], [], [], []
        for edge in rn.net.getEdges(withInternal=False):
            glist = [rn.lanes[ln.getID()] for ln in edge.getLanes() if ln.getID() in rn.lanes]
            if not glist:
                continue
            glist.sort(key=lambda g: g.index)
            g0, gn = glist[0], glist[-1]
            solid.append(px(_offset(g0.shape, -g0.width / 2 + 0.2)))
            opposite = any(o.getToNode() is edge.getFromNode()
                           for o in edge.getToNode().getOutgoing())
            (solid_y if opposite else solid).append(px(_offset(gn.shape, gn.width / 2 - 0.15)))
            for a, b in zip(glist, glist[1:]):
                mid = (a.shape + b.shape) / 2 if len(a.shape) == len(b.shape) else _offset(
                    a.shape, a.width / 2)
                dashed.extend(px(d) for d in _dashes(mid))
            tl = edge.getToNode().getType() == "traffic_light"
            if tl:
                for g in glist:
                    end, prev = g.shape[-1], g.shape[-2]
                    t = (end - prev) / max(np.linalg.norm(end - prev), 1e-9)
                    n = np.array([-t[1], t[0]])
                    p = end - 0.4 * t
                    stops.append(px(np.stack([p - n * g.width / 2, p + n * g.width / 2])))
        cv2.polylines(img, solid, False, MARK_WHITE, thick, cv2.LINE_AA, sh)
        cv2.polylines(img, solid_y, False, MARK_YELLOW, thick, cv2.LINE_AA, sh)
        cv2.polylines(img, dashed, False, MARK_WHITE, thick, cv2.LINE_AA, sh)
        cv2.polylines(img, stops, False, MARK_WHITE, max(1, int(round(0.4 * px_per_m))),
                      cv2.LINE_AA, sh)


def _box_corners(obj: np.ndarray) -> np.ndarray:
    x, y, yaw, length, width, height = obj[:6]
    c, s = math.cos(yaw), math.sin(yaw)
    dx = np.array([1, 1, -1, -1]) * length / 2
    dy = np.array([1, -1, -1, 1]) * width / 2
    bx, by = x + c * dx - s * dy, y + s * dx + c * dy
    bottom = np.stack([bx, by, np.zeros(4)], 1)
    top = np.stack([bx, by, np.full(4, height)], 1)
    return np.concatenate([bottom, top])


def _boxes_corners(objs: np.ndarray) -> np.ndarray:
    """(O, 8, 3) corners of boxes (sample.OBJ_* rows): bottom FL, FR, RR, RL, then top."""
    x, y, yaw, length, width, height = (objs[:, i:i + 1] for i in range(6))
    c, s = np.cos(yaw), np.sin(yaw)
    dx = np.array([1, 1, -1, -1])[None, :] * length / 2
    dy = np.array([1, -1, -1, 1])[None, :] * width / 2
    bx, by = x + c * dx - s * dy, y + s * dx + c * dy
    zb = np.zeros_like(bx)
    bottom = np.stack([bx, by, zb], -1)
    top = np.stack([bx, by, zb + height], -1)
    return np.concatenate([bottom, top], axis=1)


_FACES = [(4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
_LIGHT_DIR = np.array([0.4, 0.3, 0.86])


def _body_colour(obj_id: int) -> np.ndarray:
    palette = [(40, 40, 170), (170, 170, 170), (30, 30, 30), (200, 200, 200), (150, 80, 30),
               (40, 120, 200), (60, 140, 60), (120, 60, 120)]
    return np.array(palette[int(obj_id) % len(palette)], dtype=np.float32)


class CameraRenderer:
    def __init__(self, raster: TopDownRaster, camera: Camera):
        self.raster, self.camera = raster, camera
        h, w = camera.height, camera.width
        t = np.linspace(0.0, 1.0, h, dtype=np.float32)[:, None]
        self._sky = np.repeat(((1 - t) * SKY_TOP + t * SKY_HORIZON)[:, None, :], w, axis=1
                              ).astype(np.uint8)

    def render(self, ego_pose: np.ndarray, objects: np.ndarray,
               lights: np.ndarray | None = None) -> np.ndarray:
        """RGB uint8 (H, W, 3) frame from the ego pose, objects (O, 10), lights (n, 3)."""
        cam = self.camera
        m = cam.cam_from_world(ego_pose)
        r, t = m[:3, :3], m[:3, 3]
        h_img_world = cam.K @ np.stack([r[:, 0], r[:, 1], t], axis=1)
        h_img_raster = h_img_world @ self.raster.world_from_px()
        img = cv2.warpPerspective(self.raster.image, h_img_raster, (cam.width, cam.height),
                                  flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                                  borderValue=GRASS)
        # sky: rows whose viewing ray points above the horizon (no roll: a straight line)
        k_inv = np.linalg.inv(cam.K)
        up_world = np.array([0.0, 0.0, 1.0]) @ r.T  # world up in camera coordinates
        rows = np.arange(cam.height)
        rays = (k_inv @ np.stack([np.full(cam.height, cam.width / 2), rows,
                                  np.ones(cam.height)])).T
        horizon = int(np.searchsorted(-(rays @ up_world), 0.0))  # first row looking down
        horizon = min(max(horizon + 1, 0), cam.height)
        if horizon > 0:
            img[:horizon] = self._sky[cam.height - horizon:] if horizon <= cam.height else img[:0]
        self._draw_boxes(img, ego_pose, objects)
        if lights is not None and len(lights):
            self._draw_lights(img, ego_pose, lights)
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)

    def _draw_boxes(self, img: np.ndarray, ego_pose: np.ndarray, objects: np.ndarray) -> None:
        if len(objects) == 0:
            return
        cam = self.camera
        m = cam.cam_from_world(ego_pose)
        r, t = m[:3, :3], m[:3, 3]
        cam_pos = -r.T @ t
        corners = _boxes_corners(objects)                       # (O, 8, 3)
        pc = corners @ r.T + t                                  # camera frame
        z = pc[..., 2]
        keep = np.all(z > 0.3, axis=1) & (z.min(axis=1) < 120.0)
        if not np.any(keep):
            return
        objs, corners, pc, z = objects[keep], corners[keep], pc[keep], z[keep]
        uv = (pc @ cam.K.T)[..., :2] / z[..., None]
        # boxes wholly outside the image (2 px margin for anti-aliasing) draw no pixel
        lo, hi = uv.min(axis=1), uv.max(axis=1)
        seen = ((hi[:, 0] >= -2) & (lo[:, 0] < cam.width + 2) & (hi[:, 1] >= -2)
                & (lo[:, 1] < cam.height + 2))
        if not np.any(seen):
            return
        objs, corners, z, uv = objs[seen], corners[seen], z[seen], uv[seen]
        # outward face normals: top (+z), front, right, back, left
        yaw = objs[:, 2]
        c, sn = np.cos(yaw), np.sin(yaw)
        zeros, ones = np.zeros_like(c), np.ones_like(c)
        normals = np.stack([np.stack([zeros, zeros, ones], -1), np.stack([c, sn, zeros], -1),
                            np.stack([sn, -c, zeros], -1), np.stack([-c, -sn, zeros], -1),
                            np.stack([-sn, c, zeros], -1)], 1)           # (O, 5, 3)
        faces = np.array(_FACES)                                          # (5, 4)
        centres = corners[:, faces].mean(axis=2)                          # (O, 5, 3)
        visible = np.einsum("ofk,ofk->of", normals, cam_pos - centres) > 0
        shade = 0.45 + 0.55 * np.clip(normals @ _LIGHT_DIR, 0.0, None)    # (O, 5)
        base = np.array([_body_colour(int(i)) for i in objs[:, 9]])       # (O, 3)
        colours = np.clip(base.astype(np.float64)[:, None, :] * shade[..., None], 0, 255
                          ).astype(int)                                   # (O, 5, 3)
        pix = np.round(uv * 16).astype(np.int32)                          # (O, 8, 2)
        order = np.argsort(-z.mean(axis=1))
        for o in order:
            for f in np.nonzero(visible[o])[0]:
                cv2.fillConvexPoly(img, pix[o, faces[f]], colours[o, f].tolist(), cv2.LINE_AA, 4)

    def _draw_lights(self, img: np.ndarray, ego_pose: np.ndarray, lights: np.ndarray) -> None:
        cam = self.camera
        pts = np.concatenate([lights[:, :2], np.full((len(lights), 1), 3.2)], 1)
        base = np.concatenate([lights[:, :2], np.zeros((len(lights), 1))], 1)
        uv, z = cam.project_world(ego_pose, pts)
        uvb, zb = cam.project_world(ego_pose, base)
        f = cam.K[0, 0]
        for i in np.argsort(-z):
            if z[i] < 2.0 or z[i] > 80.0 or zb[i] < 2.0:
                continue
            c = (int(round(uv[i, 0])), int(round(uv[i, 1])))
            if not (-20 <= c[0] < cam.width + 20 and -20 <= c[1] < cam.height + 20):
                continue
            cv2.line(img, (int(uvb[i, 0]), int(uvb[i, 1])), c, (40, 40, 40),
                     max(1, int(f * 0.12 / z[i])))
            rad = max(1, int(round(f * 0.3 / z[i])))
            cv2.rectangle(img, (c[0] - rad - 1, c[1] - 3 * rad - 1),
                          (c[0] + rad + 1, c[1] + rad + 1), (30, 30, 30), -1)
            cv2.circle(img, c, rad, LIGHT_BGR.get(int(lights[i, 2]), (128, 128, 128)), -1,
                       cv2.LINE_AA)


def render_bev(raster: TopDownRaster, ego_pose: np.ndarray, objects: np.ndarray,
               size_px: int = 256, range_m: float = 64.0, route_xy: np.ndarray | None = None,
               future_world: np.ndarray | None = None) -> np.ndarray:
    """Bird's-eye RGB raster (size_px square), ego-centred, ego heading up, range_m wide."""
    x, y, yaw = (float(v) for v in ego_pose)
    scale = size_px / range_m  # [px/m] of the output
    # output pixel -> ego frame: forward = up, left = left
    c, s = math.cos(yaw), math.sin(yaw)
    # output (u, v) -> ego (fx, ly) -> world -> raster px
    out_to_ego = np.array([[0.0, -1 / scale, size_px / 2 / scale],
                           [-1 / scale, 0.0, size_px / 2 / scale], [0.0, 0.0, 1.0]])
    ego_to_world = np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])
    world_to_px = np.linalg.inv(raster.world_from_px())
    m = (world_to_px @ ego_to_world @ out_to_ego)[:2]
    img = cv2.warpAffine(raster.image, m, (size_px, size_px), flags=cv2.INTER_LINEAR |
                         cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_CONSTANT, borderValue=GRASS)
    def to_out(pw: np.ndarray) -> np.ndarray:
        d = np.asarray(pw)[..., :2] - np.array([x, y])
        fx, ly = d[..., 0] * c + d[..., 1] * s, -d[..., 0] * s + d[..., 1] * c
        return np.stack([size_px / 2 - ly * scale, size_px / 2 - fx * scale], -1)
    if route_xy is not None and len(route_xy) > 1:
        cv2.polylines(img, [np.round(to_out(route_xy) * 16).astype(np.int32)], False,
                      (255, 160, 40), 2, cv2.LINE_AA, 4)
    for o in objects:
        cv2.fillConvexPoly(img, np.round(to_out(_box_corners(o)[:4]) * 16).astype(np.int32),
                           (40, 40, 200), cv2.LINE_AA, 4)
    off = EGO.rear_axle_to_center_m
    ego_box = np.array([x + off * c, y + off * s, yaw, EGO.length_m, EGO.width_m, EGO.height_m])
    cv2.fillConvexPoly(img, np.round(to_out(_box_corners(ego_box)[:4]) * 16).astype(np.int32),
                       (40, 200, 40), cv2.LINE_AA, 4)
    if future_world is not None and len(future_world):
        for p in to_out(future_world):
            cv2.circle(img, (int(p[0]), int(p[1])), 2, (0, 220, 255), -1, cv2.LINE_AA)
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
