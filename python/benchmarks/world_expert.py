"""Expert driver quality over a sweep of scenes: comfort, collisions, off-road, progress.

    .venv/bin/python python/benchmarks/world_expert.py [--scenes-per-kind 10] [--duration 60]

Per map kind: sample windows (4 s of 10 Hz states, one per 2 Hz sample) that meet every comfort
bound of docs/definitions.md section 4 (target >= 99%), frames where the ego box overlaps a vehicle
(split into ego-at-fault: the other vehicle ahead of the ego's rear axle; and hit from behind),
frames with an ego corner outside the drivable area, emergency-braking steps and mean speed.
The reference is the bound itself (the ego is external to SUMO, so there is no SUMO-driven ego to
compare against in the same run).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sng.world import checks, maps
from sng.world.scene import SceneSpec, WorldCache, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes-per-kind", type=int, default=10,
                    help="scenes per map kind (default %(default)s)")
    ap.add_argument("--duration", type=float, default=60.0,
                    help="[s] per scene (default %(default)s)")
    args = ap.parse_args()
    print(f"{'kind':12s} {'windows':>8s} {'comfort ok':>11s} {'coll fault':>11s} "
          f"{'coll rear':>10s} {'off-road':>9s} {'emerg steps':>12s} {'mean v':>7s}")
    totals = np.zeros(6)
    with tempfile.TemporaryDirectory() as tmp:
        for kind in ("grid", "roundabout", "highway"):
            cache = WorldCache()
            win = ok = fault = rear = off = emerg = 0
            speeds = []
            for k in range(args.scenes_per_kind):
                path = str(maps.build_map(kind, 1000 + k // 3, tmp))
                _, log, frames = simulate(
                    SceneSpec(path, 500 + k, max_duration_s=args.duration), cache)
                rn = cache.net(path)
                oks = checks.comfort_windows(log, 41, 5)
                win += len(oks)
                ok += int(oks.sum())
                for f in frames:
                    pose = log.pose[f.step]
                    hits = checks.ego_collides(pose, f.objects)
                    for o in f.objects:
                        if int(o[9]) in hits:
                            ahead = (o[0] - pose[0]) * math.cos(pose[2]) + (
                                o[1] - pose[1]) * math.sin(pose[2]) > 0
                            fault += ahead
                            rear += not ahead
                    off += checks.ego_off_road(pose, rn.local_drivable(pose[0], pose[1], 30))
                emerg += int(log.emergency.sum())
                speeds.append(log.speed.mean())
            totals += [win, ok, fault, rear, off, emerg]
            print(f"{kind:12s} {win:8d} {100 * ok / max(win, 1):10.2f}% {fault:11d} {rear:10d} "
                  f"{off:9d} {emerg:12d} {np.mean(speeds):7.2f}")
    win, ok, fault, rear, off, emerg = totals
    print(f"{'all':12s} {int(win):8d} {100 * ok / max(win, 1):10.2f}% {int(fault):11d} "
          f"{int(rear):10d} {int(off):9d} {int(emerg):12d}")
    print("target: comfort ok >= 99% of samples; no collisions; never off the drivable area")


if __name__ == "__main__":
    main()
