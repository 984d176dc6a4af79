"""Camera render time of the traffic world (target: a 512x256 frame in <= 5 ms; the narrow
256x128 camera in <= 2.5 ms).

    .venv/bin/python python/benchmarks/world_render.py [--repeats 200] [--json OUT.json]

Rows: the baseline ``cv2.warpPerspective`` of the map raster alone (the floor of this design),
the full front-camera frame with 0 and with ~30 vehicles and lights, the narrow camera with the
same scene, the JPEG encode of a frame of each,
and a 256x256 bird's-eye raster. Median and p90 over ``--repeats`` frames along a route.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sng.world import maps
from sng.world.camera import FRONT_CAMERA, FRONT_NARROW_CAMERA
from sng.world.network import RoadNetwork
from sng.world.render import CameraRenderer, MapRaster, render_bev
from sng.world.routing import random_route
from sng.world.scene import encode_jpeg


def stats(fn, poses) -> tuple[float, float]:
    for p in poses[:5]:
        fn(p)
    ms = []
    for p in poses:
        t = time.perf_counter()
        fn(p)
        ms.append((time.perf_counter() - t) * 1e3)
    ms.sort()
    return statistics.median(ms), ms[int(0.9 * (len(ms) - 1))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=200,
                    help="frames rendered along a route per camera (default %(default)s)")
    ap.add_argument("--json", default=None, help="also write the rows and targets here")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    with tempfile.TemporaryDirectory() as tmp:
        rn = RoadNetwork(maps.build_map("roundabout", 3, tmp))
        raster = MapRaster(rn)
        plan = random_route(rn, random.Random(0))
        idx = np.linspace(0, len(plan.xy) - 3, args.repeats).astype(int)
        d = plan.xy[idx + 2] - plan.xy[idx]
        poses = [np.array([*plan.xy[i], np.arctan2(v[1], v[0])]) for i, v in zip(idx, d)]
        rng = np.random.default_rng(0)
        objs = []
        for i in rng.choice(len(plan.xy), 30):  # vehicles along the route, ahead and behind
            v = plan.xy[min(i + 2, len(plan.xy) - 1)] - plan.xy[i]
            objs.append([*plan.xy[i], np.arctan2(v[1], v[0]), 4.6, 1.8, 1.5, 0, 0, 1, i])
        objs = np.array(objs)
        lights = np.concatenate([plan.xy[::200], np.zeros((len(plan.xy[::200]), 1))], 1)
        cam = CameraRenderer(raster, FRONT_CAMERA)
        narrow = CameraRenderer(raster, FRONT_NARROW_CAMERA)
        frame = cam.render(poses[0], objs, lights)
        narrow_frame = narrow.render(poses[0], objs, lights)
        h = np.eye(3)
        rows = [
            ("baseline: warpPerspective of the raster", stats(lambda p: cv2.warpPerspective(
                raster.image, h, (FRONT_CAMERA.width, FRONT_CAMERA.height)), poses)),
            ("front camera 512x256, no vehicles", stats(
                lambda p: cam.render(p, np.zeros((0, 10))), poses)),
            ("front camera 512x256, 30 vehicles + lights", stats(
                lambda p: cam.render(p, objs, lights), poses)),
            ("narrow camera 256x128 30 deg, 30 vehicles + lights", stats(
                lambda p: narrow.render(p, objs, lights), poses)),
            ("JPEG encode (quality 85)", stats(lambda p: encode_jpeg(frame), poses)),
            ("JPEG encode narrow 256x128", stats(lambda p: encode_jpeg(narrow_frame), poses)),
            ("bird's-eye raster 256x256, 30 vehicles", stats(
                lambda p: render_bev(raster, p, objs, route_xy=plan.xy), poses)),
        ]
    base = rows[0][1][0]
    print(f"{'stage':48s} {'median ms':>10s} {'p90 ms':>8s} {'x baseline':>11s}")
    for name, (med, p90) in rows:
        print(f"{name:48s} {med:10.2f} {p90:8.2f} {med / base:11.1f}")
    targets = {"front 512x256 <= 5 ms": rows[2][1][0] <= 5.0,
               "narrow 256x128 <= 2.5 ms": rows[3][1][0] <= 2.5}
    for name, ok in targets.items():
        print(f"target: {name} -> {'met' if ok else 'NOT met'}")
    if args.json:
        Path(args.json).write_text(json.dumps(
            {"rows": {name: {"median_ms": med, "p90_ms": p90} for name, (med, p90) in rows},
             "targets": targets}, indent=1))


if __name__ == "__main__":
    main()
