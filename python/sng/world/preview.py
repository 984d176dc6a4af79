"""``sng-world preview``: one picture of a scene frame.

Left: bird's-eye view (map, route, maneuver points with their action, ego, traffic, the expert's
future). Right: the front camera with the route ahead (navigation path) projected into it.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import cv2
import numpy as np

from sng.enums import Action
from sng.geometry import world_to_ego
from sng.world import maps
from sng.world.camera import FRONT_CAMERA
from sng.world.render import CameraRenderer, render_bev
from sng.world.scene import STEPS_PER_FRAME, SceneSpec, WorldCache, simulate

# labels drawn at the maneuvers: the action's name, shortened
ACTION_LABELS = {int(a): a.name.lower().replace("turn_", "").replace("_", " ").replace(
    "enter roundabout", "roundabout").replace("u turn", "u-turn") for a in Action}


def preview(out: str | Path, kind: str = "grid", seed: int = 0, map_file: str | None = None,
            time_s: float = 10.0, bev_px: int = 512, bev_range_m: float = 120.0) -> Path:
    out = Path(out)
    if not out.parent.exists() or not out.parent.is_dir():
        raise ValueError(f"{out.parent}: output folder does not exist")
    with tempfile.TemporaryDirectory() as tmp:
        net = maps.load_user_map(map_file, tmp) if map_file else maps.build_map(kind, seed, tmp)
        cache = WorldCache()
        spec = SceneSpec(str(net), seed, max_duration_s=time_s + 4.5)
        plan, log, frames = simulate(spec, cache)
        fi = min(int(round(time_s * 2)), len(frames) - 1)
        fr = frames[fi]
        pose = log.pose[fr.step]
        s = float(log.s[fr.step])
        future = log.pose[fr.step + STEPS_PER_FRAME: fr.step + 8 * STEPS_PER_FRAME + 1:
                          STEPS_PER_FRAME, :2]
        raster = cache.raster(str(net))
        bev = render_bev(raster, pose, fr.objects, bev_px, bev_range_m, plan.xy, future)
        bev = cv2.cvtColor(bev, cv2.COLOR_RGB2BGR)
        scale = bev_px / bev_range_m
        for m in plan.maneuvers:
            p = plan.xy[min(int(np.searchsorted(plan.s, m[0])), len(plan.xy) - 1)]
            fx, ly = world_to_ego(p, pose)
            u, v = int(bev_px / 2 - ly * scale), int(bev_px / 2 - fx * scale)
            if 0 <= u < bev_px and 0 <= v < bev_px:
                cv2.circle(bev, (u, v), 5, (0, 0, 255), -1)
                label = ACTION_LABELS.get(int(m[1]), "?") + (f" exit {int(m[3])}" if m[3] else "")
                cv2.putText(bev, label, (u + 6, v), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                            (255, 255, 255), 1, cv2.LINE_AA)
        cam = CameraRenderer(raster, FRONT_CAMERA)
        img = cv2.cvtColor(cam.render(pose, fr.objects, fr.lights), cv2.COLOR_RGB2BGR)
        ahead = (plan.s >= s) & (plan.s <= s + 60.0)
        pts = np.concatenate([plan.xy[ahead], np.zeros((int(ahead.sum()), 1))], 1)
        uv, z = FRONT_CAMERA.project_world(pose, pts)
        uv = uv[z > 0.5]
        if len(uv) > 1:
            cv2.polylines(img, [np.round(uv * 16).astype(np.int32)], False, (0, 160, 255), 2,
                          cv2.LINE_AA, 4)
        cv2.putText(img, f"{plan.edges[0]} t={fr.t:.1f}s s={s:.0f}m v={log.speed[fr.step]:.1f}m/s",
                    (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (20, 20, 20), 1, cv2.LINE_AA)
        h = max(bev.shape[0], img.shape[0])
        def pad(a: np.ndarray) -> np.ndarray:
            return np.pad(a, ((0, h - a.shape[0]), (0, 0), (0, 0)), constant_values=255)
        pic = np.hstack([pad(bev), pad(img)])
        if not cv2.imwrite(str(out), pic):
            raise ValueError(f"{out}: could not write the image")
    return out
