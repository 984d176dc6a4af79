"""PDM scoring throughput on one core: scenes/s (target: >= 200 scenes/s per core).

Scenes: the straight two-lane road of sng.eval.handmade with 12 vehicles around the ego (random,
seeded), one constant-velocity plan each. Rows:
  per-scene, reference included   one scene at a time, PDM-Closed reference computed (baseline)
  batched, reference included     all scenes in one call, reference computed (no cache at all)
  batched, reference cached       the reference progress already known (what NAVSIM's metric
                                  cache holds; here it is computed in-process on first use)
Each row runs twice: with the C++ hot loops (sng._pdm: plan tracking, IDM rollout, polyline
projection, NC / TTC / DAC) and, as the baseline in the same run, with the Python
implementations that the tests keep as references (tests/test_pdm_simulation.py,
test_pdm_reference_idm.py, test_pdm_polyline.py, and test_pdm_collision_metrics.py's NC / TTC /
DAC written after NAVSIM's PDMScorer loops with shapely) patched in; it also checks that both
give the same PDMS on every scene of the baseline's (the first --baseline-scenes: the Python
NC / TTC reference is slow). "vs baseline" is against the Python per-scene row's scenes/s.
Run: PYTHONPATH=python .venv/bin/python python/benchmarks/pdm_score.py [--scenes N]
     [--json docs/results/pdm_score.json]   (a record for python/benchmarks/results.py)
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: no BLAS threads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import contextlib
import sys
import time
import types
from collections.abc import Iterator
from pathlib import Path

import numpy as np

import results
import sng.eval.pdm
import sng.eval.reference
import sng.eval.simulation
import sng.geometry
from sng import _pdm
from sng.eval.config import ReferencePlannerConfig
from sng.eval.handmade import LANE_WIDTH_M, straight_plan, straight_road_scene, vehicle
from sng.eval.reference import ReferencePlanner

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from test_pdm_collision_metrics import python_collision_scores
from test_pdm_polyline import numpy_project_points
from test_pdm_reference_idm import numpy_idm_rollout
from test_pdm_simulation import numpy_simulate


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


@contextlib.contextmanager
def numpy_implementations() -> Iterator[None]:
    """Swap the C++ hot loops for the former numpy code (the tests' references) meanwhile."""

    def simulate(reference, speed_mps, tracker_config, ego, accel_mps2=0.0, steer_rad=0.0):
        return sng.eval.simulation.SimulatedStates(
            *numpy_simulate(reference, speed_mps, tracker_config, ego, accel_mps2, steer_rad))

    def idm_rollout(speed_mps, desired_speed_mps, lateral_offsets_m, rear_s, front_s, speed,
                    lateral_m, half_width_m, stop_s, front_m, dt_s, num_steps, params):
        cfg = ReferencePlannerConfig(
            idm_min_gap_m=params.min_gap_m, idm_time_headway_s=params.time_headway_s,
            idm_max_accel_mps2=params.max_accel_mps2,
            idm_comfort_decel_mps2=params.comfort_decel_mps2, idm_exponent=params.exponent)
        return numpy_idm_rollout(speed_mps, desired_speed_mps, lateral_offsets_m, rear_s,
                                 front_s, speed, lateral_m, half_width_m, stop_s, front_m, dt_s,
                                 cfg)

    def project(points, polyline):
        return numpy_project_points(points, polyline)

    patches = [(sng.eval.simulation, "simulate", simulate),
               (sng.eval.pdm, "collision_scores", python_collision_scores),
               (sng.eval.reference, "_pdm",
                types.SimpleNamespace(IdmRollout=idm_rollout, IdmParams=_pdm.IdmParams)),
               (sng.geometry, "project_points", project),
               (sng.eval.reference, "project_points", project)]
    saved = [(mod, name, getattr(mod, name)) for mod, name, _ in patches]
    try:
        for mod, name, value in patches:
            setattr(mod, name, value)
        yield
    finally:
        for mod, name, value in saved:
            setattr(mod, name, value)


def measure(scenes: list, plans: list) -> list[float]:
    """Seconds for the three modes (per-scene, batched, batched with the reference cached)."""
    ref = ReferencePlanner()
    t_single = timed(lambda: [ref.score_with_reference(s, p) for s, p in zip(scenes, plans)])
    ref = ReferencePlanner()
    t_batch = timed(lambda: ref.score_many_with_reference(scenes, plans))
    t_cached = timed(lambda: ref.score_many_with_reference(scenes, plans))
    return [t_single, t_batch, t_cached]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenes", type=int, default=200)
    parser.add_argument("--baseline-scenes", type=int, default=20,
                        help="scenes of the Python baseline rows (its rate is per scene)")
    parser.add_argument("--json", type=Path, default=None, help="write a results record here")
    args = parser.parse_args()
    meta = results.start()
    scenes = make_scenes(args.scenes)
    plans = [straight_plan(float(s.ego_state[0])) for s in scenes]
    ReferencePlanner().plan(scenes[0])  # warm caches (LQR gain table, Savitzky-Golay matrices)
    nb = max(1, min(args.baseline_scenes, len(scenes)))
    with numpy_implementations():
        ReferencePlanner().plan(scenes[1 % len(scenes)])
        before = [t * len(scenes) / nb for t in measure(scenes[:nb], plans[:nb])]
    after = measure(scenes, plans)
    # Same plans, same scores: the two implementations agree (checked on the baseline's scenes).
    with numpy_implementations():
        old = ReferencePlanner().score_many_with_reference(scenes[:nb], plans[:nb])
    new = ReferencePlanner().score_many_with_reference(scenes[:nb], plans[:nb])
    worst = max(float(np.max(np.abs(a.pdms - b.pdms))) for a, b in zip(old, new))
    modes = ["per-scene, reference included", "batched, reference included",
             "batched, reference cached"]
    rows = [(f"{m} ({impl})", t) for impl, times in (("Python", before), ("C++", after))
            for m, t in zip(modes, times)]
    base = before[0]
    print(f"PDM score, {args.scenes} scenes x 12 objects (Python baseline: the first {nb}), "
          f"1 thread; max |PDMS(C++) - PDMS(Python)| = {worst:.1e}")
    print(f"| {'mode':<44} | {'scenes/s':>9} | {'ms/scene':>9} | {'vs baseline':>11} |")
    print(f"|{'-' * 46}|{'-' * 11}|{'-' * 11}|{'-' * 13}|")
    for name, t in rows:
        print(f"| {name:<44} | {args.scenes / t:9.1f} | {1e3 * t / args.scenes:9.2f} | "
              f"{base / t:10.2f}x |")
    # The tracking simulation alone: every reference proposal of every scene, one batch.
    props = np.concatenate([r.proposals for r in ReferencePlanner().plan_many(scenes)])
    speeds = np.repeat([float(s.ego_state[0]) for s in scenes], len(props) // len(scenes))
    cfg = ReferencePlanner().scorer.config
    reference = sng.eval.simulation.reference_from_plans(props, speeds, cfg.tracker.dt_s,
                                                         cfg.num_steps)
    t_np = min(timed(lambda: numpy_simulate(reference, speeds, cfg.tracker, cfg.ego))
               for _ in range(3))
    t_cc = min(timed(lambda: sng.eval.simulation.simulate(reference, speeds, cfg.tracker,
                                                          cfg.ego)) for _ in range(3))
    print(f"\nTracking simulation alone, {len(props)} plans x {cfg.num_steps} steps, one batch "
          f"(best of 3): "
          f"numpy {1e6 * t_np / len(props):.2f} us/plan, C++ {1e6 * t_cc / len(props):.2f} "
          f"us/plan ({t_np / t_cc:.1f}x)")
    if args.json:
        results.write_record(args.json, "pdm_score", {
            "scenes": args.scenes, "baseline_scenes": nb, "max_pdms_diff": worst,
            "rows": [{"mode": m, "impl": impl, "scenes_per_s": args.scenes / t,
                      "ms_per_scene": 1e3 * t / args.scenes, "vs_baseline": base / t}
                     for impl, times in (("Python", before), ("C++", after))
                     for m, t in zip(modes, times)],
            "tracking": {"plans": len(props), "numpy_us_per_plan": 1e6 * t_np / len(props),
                         "cpp_us_per_plan": 1e6 * t_cc / len(props)}}, meta)

if __name__ == "__main__":
    main()
