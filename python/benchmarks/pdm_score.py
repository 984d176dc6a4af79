"""PDM scoring throughput on one core: scenes/s (target: >= 200 scenes/s per core).

Scenes: the straight two-lane road of sng.eval.handmade with 12 vehicles around the ego (random,
seeded), one constant-velocity plan each. Rows:
  per-scene, reference included   one scene at a time, PDM-Closed reference computed (baseline)
  batched, reference included     all scenes in one call, reference computed (no cache at all)
  batched, reference cached       the reference progress already known (what NAVSIM's metric
                                  cache holds; here it is computed in-process on first use)
Run: PYTHONPATH=python .venv/bin/python python/benchmarks/pdm_score.py [--scenes N]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: no BLAS threads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import time

import numpy as np
from sng.eval.handmade import LANE_WIDTH_M, straight_plan, straight_road_scene, vehicle
from sng.eval.reference import ReferencePlanner


def make_scenes(n: int, seed: int = 0) -> list:
    rng = np.random.default_rng(seed)
    scenes = []
    for i in range(n):
        objs = []
        for k in range(12):
            x = 50.0 + rng.uniform(-40, 80)
            lane = rng.integers(0, 2)
            if lane == 0 and abs(x - 50.0) < 8:
                x += 16.0
            objs.append(vehicle(x, lane * LANE_WIDTH_M, vx=rng.uniform(0, 14), object_id=k))
        scenes.append(straight_road_scene(f"bench{i}", speed_mps=float(rng.uniform(5, 14)),
                                          objects=objs))
    return scenes


def timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenes", type=int, default=200)
    args = parser.parse_args()
    scenes = make_scenes(args.scenes)
    plans = [straight_plan(float(s.ego_state[0])) for s in scenes]
    ReferencePlanner().plan(scenes[0])  # warm caches (LQR gain table, Savitzky-Golay matrices)

    ref = ReferencePlanner()
    t_single = timed(lambda: [ref.score_with_reference(s, p) for s, p in zip(scenes, plans)])
    ref = ReferencePlanner()
    t_batch = timed(lambda: ref.score_many_with_reference(scenes, plans))
    t_cached = timed(lambda: ref.score_many_with_reference(scenes, plans))
    rows = [("per-scene, reference included (baseline)", t_single),
            ("batched, reference included", t_batch),
            ("batched, reference cached", t_cached)]
    print(f"PDM score, {args.scenes} scenes x 12 objects, 1 thread")
    print(f"| {'mode':<42} | {'scenes/s':>9} | {'ms/scene':>9} | {'vs baseline':>11} |")
    print(f"|{'-' * 44}|{'-' * 11}|{'-' * 11}|{'-' * 13}|")
    for name, t in rows:
        print(f"| {name:<42} | {args.scenes / t:9.1f} | {1e3 * t / args.scenes:9.2f} | "
              f"{t_single / t:10.2f}x |")


if __name__ == "__main__":
    main()
