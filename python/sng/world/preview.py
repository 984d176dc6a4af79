"""``sng-world preview``: one picture of what a map and a scene on it are.

    +--------------------------+--------------------------+
    | the whole map, the route | bird's-eye view of the   |
    | (start, goal, maneuvers, | scene frame (traffic,    |
    | the ego at the frame)    | route, expert future)    |
    +--------------------------+--------------------------+
    | front camera, the route  | SNG text, command, route |
    | ahead projected into it  | summary, legend          |
    +--------------------------+--------------------------+

The frame is the expert approaching the route's first maneuver (``frame_index``), or the frame
at ``time_s`` when one is given.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import cv2
import numpy as np

from sng import core
from sng.enums import Action
from sng.geometry import world_to_ego
from sng.world import maps
from sng.world.camera import FRONT_CAMERA
from sng.world.render import CameraRenderer, render_bev
from sng.world.scene import STEPS_PER_FRAME, SceneSpec, WorldCache, core_route, simulate

# labels drawn at the maneuvers: the action's name, shortened
ACTION_LABELS = {int(a): a.name.lower().replace("turn_", "").replace("_", " ").replace(
    "enter roundabout", "roundabout").replace("u turn", "u-turn") for a in Action}


def maneuver_label(m: np.ndarray) -> str:
    """A maneuver row (s, action, hint, exit) as drawn: 'left', 'roundabout exit 2', 'exit 2'
    (a roundabout's exit: action none)."""
    if int(m[1]) == Action.NONE and m[3]:
        return f"exit {int(m[3])}"
    return ACTION_LABELS.get(int(m[1]), "?") + (f" exit {int(m[3])}" if m[3] else "")
PANEL_PX = 512             # [px] side of the map and bird's-eye panels (the camera's width)
APPROACH_M = 25.0          # [m] the frame shown: this far before the first maneuver (rear axle)
SCENE_S = 90.0             # [s] simulated at most to reach the first maneuver
# colours (BGR) as drawn by render.render_bev and here
ROUTE_BGR = (255, 160, 40)
EGO_BGR = (40, 200, 40)
TRAFFIC_BGR = (40, 40, 200)
FUTURE_BGR = (0, 220, 255)
MANEUVER_BGR = (0, 0, 255)
CAMERA_PATH_BGR = (0, 160, 255)
TEXT_BGR = (30, 30, 30)
LEGEND = [("route", ROUTE_BGR), ("ego (expert)", EGO_BGR), ("traffic", TRAFFIC_BGR),
          ("expert future 0.5-4 s", FUTURE_BGR), ("maneuver", MANEUVER_BGR),
          ("route in the camera", CAMERA_PATH_BGR)]


def frame_index(frame_s: np.ndarray, maneuver_s: np.ndarray, frame_t: np.ndarray,
                time_s: float | None) -> int:
    """The frame to show: the one at ``time_s`` when given; else the last frame at most
    APPROACH_M before the first maneuver (the first frame when the scene starts closer, the
    frame at 10 s when the route has no maneuver)."""
    n = len(frame_s)
    if n == 0:
        raise ValueError("preview: the scene recorded no frame")
    if time_s is not None:
        return int(min(np.searchsorted(frame_t, time_s - 1e-9), n - 1))
    if len(maneuver_s) == 0:
        return int(min(np.searchsorted(frame_t, 10.0 - 1e-9), n - 1))
    before = np.nonzero(frame_s <= float(maneuver_s[0]) - APPROACH_M)[0]
    return int(before[-1]) if len(before) else 0


def _overview(raster, plan, pose: np.ndarray) -> np.ndarray:
    """The whole map (north up) in a PANEL_PX square: the route, start, goal, maneuvers, ego."""
    img = raster.image
    scale = PANEL_PX / max(img.shape[:2])
    small = cv2.resize(img, (max(1, round(img.shape[1] * scale)),
                             max(1, round(img.shape[0] * scale))), interpolation=cv2.INTER_AREA)
    out = np.full((PANEL_PX, PANEL_PX, 3), 235, np.uint8)
    oy, ox = (PANEL_PX - small.shape[0]) // 2, (PANEL_PX - small.shape[1]) // 2
    out[oy:oy + small.shape[0], ox:ox + small.shape[1]] = small

    def px(p: np.ndarray) -> np.ndarray:
        return np.round((raster.to_px(p) * scale + [ox, oy]) * 16).astype(np.int32)

    cv2.polylines(out, [px(plan.xy)], False, ROUTE_BGR, 3, cv2.LINE_AA, 4)
    for m in plan.maneuvers:
        p = plan.xy[min(int(np.searchsorted(plan.s, m[0])), len(plan.xy) - 1)]
        cv2.circle(out, tuple(int(v) for v in px(p) // 16), 4, MANEUVER_BGR, -1, cv2.LINE_AA)
    start, goal = (tuple(int(v) for v in px(plan.xy[i]) // 16) for i in (0, -1))
    cv2.circle(out, start, 6, EGO_BGR, 2, cv2.LINE_AA)
    cv2.rectangle(out, (goal[0] - 5, goal[1] - 5), (goal[0] + 5, goal[1] + 5), MANEUVER_BGR, 2)
    e = tuple(int(v) for v in px(pose[:2]) // 16)
    cv2.circle(out, e, 5, EGO_BGR, -1, cv2.LINE_AA)
    _text(out, ["whole map: route (start o, goal [])"], (8, 18))
    return out


def _text(img: np.ndarray, lines: list[str], origin: tuple[int, int], scale: float = 0.45,
          step_px: int = 18) -> int:
    """Lines of text from ``origin`` downward; returns the row below the last."""
    x, y = origin
    for line in lines:
        cv2.putText(img, line, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, TEXT_BGR, 1, cv2.LINE_AA)
        y += step_px
    return y


def _wrap(text: str, width: int = 56) -> list[str]:
    words, lines, cur = text.split(), [], ""
    for w in words:
        if cur and len(cur) + 1 + len(w) > width:
            lines.append(cur)
            cur = w
        else:
            cur = f"{cur} {w}".strip()
    return lines + ([cur] if cur else [])


def _info_panel(height: int, map_name: str, plan, frame_t: float, s: float, v: float,
                sng) -> np.ndarray:
    """The SNG the planner is told at the frame, the route in words, the legend."""
    img = np.full((height, PANEL_PX, 3), 250, np.uint8)
    mans = ", ".join(f"{maneuver_label(m)} @{m[0]:.0f} m" for m in plan.maneuvers[:4]) or "none"
    y = _text(img, ["SNG (what the planner is told):"], (8, 20), 0.5)
    y = _text(img, ["  " + ln for ln in _wrap(f'"{sng.text}"' if sng.text else "(none)")],
              (8, y))
    y = _text(img, [(f"  command {core.CommandName(sng.command)}, next maneuver in "
                     f"{sng.tbt.distance_m:.0f} m"),
                    f"map {map_name}: route {plan.length:.0f} m, {len(plan.edges)} edges",
                    *_wrap(f"maneuvers: {mans}", 62)[:2],
                    f"frame t={frame_t:.1f} s, s={s:.0f} m, v={v:.1f} m/s"], (8, y + 4))
    rows = (len(LEGEND) + 1) // 2  # the legend in two columns at the bottom
    for i, (name, colour) in enumerate(LEGEND):
        x, y = 10 + (i // rows) * (PANEL_PX // 2), height - 8 - 17 * (rows - 1 - i % rows)
        cv2.rectangle(img, (x, y - 10), (x + 14, y + 2), colour, -1)
        _text(img, [name], (x + 22, y))
    return img


def preview(out: str | Path, kind: str = "grid", seed: int = 0, map_file: str | None = None,
            time_s: float | None = None, bev_range_m: float = 120.0) -> Path:
    out = Path(out)
    if not out.parent.exists() or not out.parent.is_dir():
        raise ValueError(f"{out.parent}: output folder does not exist")
    if time_s is not None and not (np.isfinite(time_s) and time_s >= 0):
        raise ValueError(f"--time: must be finite and >= 0 s, got {time_s}")
    with tempfile.TemporaryDirectory() as tmp:
        net = maps.load_user_map(map_file, tmp) if map_file else maps.build_map(kind, seed, tmp)
        cache = WorldCache()
        duration = SCENE_S if time_s is None else time_s + 4.5
        plan, log, frames = simulate(SceneSpec(str(net), seed, max_duration_s=duration), cache)
        fi = frame_index(np.array([log.s[f.step] for f in frames]), plan.maneuvers[:, 0],
                         np.array([f.t for f in frames]), time_s)
        fr = frames[fi]
        pose = log.pose[fr.step]
        s = float(log.s[fr.step])
        v = float(log.speed[fr.step])
        future = log.pose[fr.step + STEPS_PER_FRAME: fr.step + 8 * STEPS_PER_FRAME + 1:
                          STEPS_PER_FRAME, :2]
        raster = cache.raster(str(net))
        bev = cv2.cvtColor(render_bev(raster, pose, fr.objects, PANEL_PX, bev_range_m, plan.xy,
                                      future), cv2.COLOR_RGB2BGR)
        scale = PANEL_PX / bev_range_m
        for m in plan.maneuvers:
            p = plan.xy[min(int(np.searchsorted(plan.s, m[0])), len(plan.xy) - 1)]
            fx, ly = world_to_ego(p, pose)
            u, w = int(PANEL_PX / 2 - ly * scale), int(PANEL_PX / 2 - fx * scale)
            if 0 <= u < PANEL_PX and 0 <= w < PANEL_PX:
                cv2.circle(bev, (u, w), 5, MANEUVER_BGR, -1)
                cv2.putText(bev, maneuver_label(m), (u + 6, w), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                            (255, 255, 255), 1, cv2.LINE_AA)
        cv2.putText(bev, f"scene at t={fr.t:.1f} s ({bev_range_m:.0f} m, heading up)", (8, 18),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
        cam = CameraRenderer(raster, FRONT_CAMERA)
        img = cv2.cvtColor(cam.render(pose, fr.objects, fr.lights), cv2.COLOR_RGB2BGR)
        ahead = (plan.s >= s) & (plan.s <= s + 60.0)
        pts = np.concatenate([plan.xy[ahead], np.zeros((int(ahead.sum()), 1))], 1)
        uv, z = FRONT_CAMERA.project_world(pose, pts)
        uv = uv[z > 0.5]
        if len(uv) > 1:
            cv2.polylines(img, [np.round(uv * 16).astype(np.int32)], False, CAMERA_PATH_BGR, 2,
                          cv2.LINE_AA, 4)
        if img.shape[1] != PANEL_PX:  # a camera of another width: scaled to the panel
            img = cv2.resize(img, (PANEL_PX, round(img.shape[0] * PANEL_PX / img.shape[1])))
        sng = core.ComputeSng(core_route(plan), pose, v, s_hint=s)
        info = _info_panel(img.shape[0], net.name.replace(".net.xml", ""), plan, fr.t, s, v,
                           sng)
        pic = np.vstack([np.hstack([_overview(raster, plan, pose), bev]),
                         np.hstack([img, info])])
        if not cv2.imwrite(str(out), pic):
            raise ValueError(f"{out}: could not write the image")
    return out
