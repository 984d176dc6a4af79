"""PDM scoring throughput on one core: scenes/s (target: >= 200 scenes/s per core).

Scenes: the straight two-lane road of sng.eval.handmade with 12 vehicles around the ego (random,
seeded), one constant-velocity plan each. Rows:
  per-scene, reference included   one scene at a time, PDM-Closed reference computed (baseline)
  batched, reference included     all scenes in one call, reference computed (no cache at all)
  batched, reference cached       the reference progress already known (what NAVSIM's metric
                                  cache holds; here it is computed in-process on first use)
The hot loops run in C++ (sng._pdm: plan tracking, IDM rollout, polyline projection, NC / TTC /
DAC); "vs baseline" is against the per-scene row's scenes/s, measured in the same run (what a
caller scoring one scene at a time gets). The Python references the C++ loops replaced live in the
tests (tests/test_pdm_simulation.py, test_pdm_reference_idm.py, test_pdm_polyline.py,
test_pdm_collision_metrics.py), which check that both give the same scores. A last line times the
tracking simulation alone (every reference proposal of every scene in one batch).
Run: PYTHONPATH=python .venv/bin/python python/benchmarks/pdm_score.py [--scenes N]
     [--json docs/results/pdm_score.json]   (a record for python/benchmarks/results.py)
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: no BLAS threads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import time
from pathlib import Path

import numpy as np

import results
import sng.eval.simulation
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


def measure(scenes: list, plans: list) -> list[float]:
    """Seconds for the three modes (per-scene, batched, batched with the reference cached)."""
    ref = ReferencePlanner()
    t_single = timed(lambda: [ref.score_with_reference(s, p) for s, p in zip(scenes, plans)])
    ref = ReferencePlanner()
    t_batch = timed(lambda: ref.score_many_with_reference(scenes, plans))
    t_cached = timed(lambda: ref.score_many_with_reference(scenes, plans))
    return [t_single, t_batch, t_cached]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenes", type=int, default=200,
                        help="number of seeded random scenes (default 200)")
    parser.add_argument("--json", type=Path, default=None,
                        help="write a results record here (python/benchmarks/results.py)")
    args = parser.parse_args()
    meta = results.start()
    scenes = make_scenes(args.scenes)
    plans = [straight_plan(float(s.ego_state[0])) for s in scenes]
    ReferencePlanner().plan(scenes[0])  # warm caches (LQR gain table, Savitzky-Golay matrices)
    times = measure(scenes, plans)
    modes = ["per-scene, reference included (baseline)", "batched, reference included",
             "batched, reference cached"]
    base = times[0]
    print(f"PDM score, {args.scenes} scenes x 12 objects, C++ hot loops, 1 thread")
    print(f"| {'mode':<44} | {'scenes/s':>9} | {'ms/scene':>9} | {'vs baseline':>11} |")
    print(f"|{'-' * 46}|{'-' * 11}|{'-' * 11}|{'-' * 13}|")
    for name, t in zip(modes, times):
        print(f"| {name:<44} | {args.scenes / t:9.1f} | {1e3 * t / args.scenes:9.2f} | "
              f"{base / t:10.2f}x |")
    # The tracking simulation alone: every reference proposal of every scene, one batch.
    props = np.concatenate([r.proposals for r in ReferencePlanner().plan_many(scenes)])
    speeds = np.repeat([float(s.ego_state[0]) for s in scenes], len(props) // len(scenes))
    cfg = ReferencePlanner().scorer.config
    reference = sng.eval.simulation.reference_from_plans(props, speeds, cfg.tracker.dt_s,
                                                         cfg.num_steps)
    t_cc = min(timed(lambda: sng.eval.simulation.simulate(reference, speeds, cfg.tracker,
                                                          cfg.ego)) for _ in range(3))
    print(f"\nTracking simulation alone, {len(props)} plans x {cfg.num_steps} steps, one batch "
          f"(best of 3): {1e6 * t_cc / len(props):.2f} us/plan")
    if args.json:
        results.write_record(args.json, "pdm_score", {
            "scenes": args.scenes,
            "rows": [{"mode": m, "impl": "C++", "scenes_per_s": args.scenes / t,
                      "ms_per_scene": 1e3 * t / args.scenes, "vs_baseline": base / t}
                     for m, t in zip(modes, times)],
            "tracking": {"plans": len(props), "cpp_us_per_plan": 1e6 * t_cc / len(props)}},
            meta)


if __name__ == "__main__":
    main()
