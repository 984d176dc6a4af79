"""Speed of sng.core.ComputeSngBatch for dataset building (issue 3 target: 10,000 poses <= 20 ms).

Same route as cpp/sng/sng_core_benchmark.cc: 5 km, 5,000 points, a maneuver every 250 m. Prints a
table (wall and CPU time): the batch with progress hints, with noise, without hints, and the
baseline measured in the same run, a Python loop of ComputeSng over the same poses.

    PYTHONPATH=python .venv/bin/python python/benchmarks/sng_batch.py [--poses 10000] [--repeats 7]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable

import numpy as np

from sng import core


def make_route() -> core.Route:
    pts = np.zeros((5000, 2))
    yaw = 0.0
    for i in range(1, 5000):
        yaw += 0.02 * math.sin((i - 1) / 150.0)
        pts[i] = pts[i - 1] + [math.cos(yaw), math.sin(yaw)]
    maneuvers = []
    for s in range(250, 4990, 250):
        roundabout = s % 500 == 0
        maneuvers.append([s, 8 if roundabout else 3, 7 if roundabout else 1,
                          2 if roundabout else 0])
    return core.Route(pts, np.array(maneuvers, dtype=float))


def make_poses(route: core.Route, n: int) -> tuple[np.ndarray, np.ndarray]:
    s = route.length * (np.arange(n) + 0.5) / n
    xy = route.PointsAt(s) + [0.3, -0.2]
    yaw = np.array([route.YawAt(v) for v in s]) + 0.05
    return np.column_stack([xy, yaw]), s - 0.5


def best_of(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Fastest of `repeats` runs: (wall ms, CPU ms of this process). On a shared machine the CPU
    time is the figure that other load does not inflate."""
    best_wall, best_cpu = math.inf, math.inf
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        best_wall = min(best_wall, time.perf_counter() - w0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best_wall * 1e3, best_cpu * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=10000,
                        help="poses per batch (default %(default)s)")
    parser.add_argument("--repeats", type=int, default=7,
                        help="timed runs, best kept (default %(default)s)")
    args = parser.parse_args()
    route = make_route()
    poses, hints = make_poses(route, args.poses)
    speeds = np.full(args.poses, 10.0)
    params = core.SngParams()
    noisy = core.SngParams()
    noisy.noise.enabled = True

    def loop() -> None:
        for i in range(args.poses):
            core.ComputeSng(route, poses[i], speeds[i], hints[i], params)

    rows = [
        ("python loop of ComputeSng, hinted (baseline)", best_of(loop, max(1, args.repeats // 3))),
        ("ComputeSngBatch, s_hints", best_of(
            lambda: core.ComputeSngBatch(route, poses, speeds, params, s_hints=hints),
            args.repeats)),
        ("ComputeSngBatch, s_hints, noise on", best_of(
            lambda: core.ComputeSngBatch(route, poses, speeds, noisy, s_hints=hints),
            args.repeats)),
        ("ComputeSngBatch, no hints (global search)", best_of(
            lambda: core.ComputeSngBatch(route, poses, speeds, params), args.repeats)),
    ]
    base = rows[0][1][1]
    print(f"route: {route.length:.0f} m, {len(route.points)} points, "
          f"{len(route.maneuvers)} maneuvers; poses: {args.poses}; best of {args.repeats}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(f"{'case':<46} {'wall ms':>8} {'CPU ms':>8} {'CPU us/pose':>12} {'vs loop':>8}")
    for name, (wall, cpu) in rows:
        print(f"{name:<46} {wall:8.2f} {cpu:8.2f} {cpu * 1e3 / args.poses:12.3f} "
              f"{base / cpu:7.1f}x")

if __name__ == "__main__":
    main()
