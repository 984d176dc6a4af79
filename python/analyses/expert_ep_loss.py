"""Where the closed-loop expert loses ego progress (EP) against the PDM-Closed reference: every
replan of the world's expert on a suite, scored as `closedloop` scores it, its EP loss in PDMS
points (5/12 x (1 - EP), averaged over all replans) split by what the scene shows.

Categories (by route and scene, not by the expert's internal state), first match wins:
- "goal within 60 m": the route ends less than 60 m ahead (without a run-out the expert brakes
  for it);
- "standing": the ego stands and its plan does too (give-way lines, queues, red lights);
- "slower, curve ahead" / "slower, light ahead" / "slower, object ahead" / "slower, other": the
  plan's last pose is > 2 m/s slower than the reference's chosen proposal, and the route within
  the reference's reach (+10 m) has a curvature > 0.04 1/m (3.5 m average) / a red or yellow
  stop line is in the scene / a vehicle is within 40 m ahead and 15 m aside / none of these;
- "similar end speed": the rest (the plan ends at about the reference's speed but got there
  slower: 0.95 x the limit, gentler acceleration).

Run: PYTHONPATH=python .venv/bin/python python/analyses/expert_ep_loss.py [--suite default]
     [--seed 0] [--maps DIR] [--json docs/results/expert_ep_loss.json]   (~1.5 min for the
     default suite; --json writes a record for python/benchmarks/results.py)
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

import numpy as np

from sng.eval import closed_loop
from sng.eval.reference import ReferencePlanner
from sng.eval.replans import with_object_futures
from sng.eval.scene import Scene

CURVATURE_1_PER_M = 0.04
SLOWER_MPS = 2.0

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import results  # noqa: E402  (python/benchmarks/results.py: the record format)


def end_speed(plan: np.ndarray) -> float:
    return float(np.hypot(*(plan[-1, :2] - plan[-2, :2])) / 0.5)


def category(scene: Scene, plan: np.ndarray, proposal: np.ndarray, reach_m: float) -> str:
    xy = scene.route_xy
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    if s[-1] - scene.route_s < 60.0:
        return "goal within 60 m"
    v_end, v_ref = end_speed(plan), end_speed(proposal)
    if scene.speed_mps < 0.5 and v_end < 0.5:
        return "standing"
    if v_end >= v_ref - SLOWER_MPS:
        return "similar end speed"
    yaw = np.unwrap(np.arctan2(*np.gradient(xy, axis=0)[:, ::-1].T))
    kappa = np.convolve(np.abs(np.gradient(yaw, s)), np.ones(7) / 7, mode="same")
    ahead = (s > scene.route_s) & (s < scene.route_s + reach_m + 10.0)
    if ahead.any() and kappa[ahead].max() > CURVATURE_1_PER_M:
        return "slower, curve ahead"
    lights = scene.traffic_lights
    if len(lights) and np.any(lights[:, 2] < 2):
        return "slower, light ahead"
    if len(scene.objects):
        d = scene.objects[:, :2] - scene.ego_pose[:2]
        c, sn = np.cos(scene.ego_pose[2]), np.sin(scene.ego_pose[2])
        fwd, lat = d[:, 0] * c + d[:, 1] * sn, -d[:, 0] * sn + d[:, 1] * c
        if np.any((fwd > 0) & (fwd < 40.0) & (np.abs(lat) < 15.0)):
            return "slower, object ahead"
    return "slower, other"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suite", default="default",
                        help="closed-loop suite whose expert replans are scored (default default)")
    parser.add_argument("--seed", type=int, default=0, help="suite seed (default 0)")
    parser.add_argument("--maps", type=Path, default=Path("/tmp/expert_ep_loss_maps"),
                        help="folder for the suite's generated maps (default %(default)s)")
    parser.add_argument("--json", type=Path, default=None,
                        help="write a results record here (python/benchmarks/results.py)")
    args = parser.parse_args()
    meta = results.start()
    t0 = time.perf_counter()
    routes = closed_loop.suite_replans(args.suite, closed_loop.WorldExpert(), args.maps,
                                       args.seed)
    loss: collections.Counter = collections.Counter()
    count: collections.Counter = collections.Counter()
    total = 0
    eps, pdms = [], []
    for scenes, plans in routes.values():
        full = with_object_futures(scenes)
        reference = ReferencePlanner()
        scored = reference.score_many_with_reference(full, [p[None] for p in plans])
        refs = reference.plan_many(full)
        for sc, p, r, ref in zip(full, plans, scored, refs):
            cat = category(sc, p, ref.proposals[ref.best], ref.weighted_progress_m)
            loss[cat] += 5.0 / 12.0 * (1.0 - float(r.ep[0]))
            count[cat] += 1
            total += 1
            eps.append(float(r.ep[0]))
            pdms.append(float(r.pdms[0]))
    print(f"Expert replans, suite {args.suite}, seed {args.seed}: {total} replans, "
          f"PDMS {100 * np.mean(pdms):.2f}, EP {100 * np.mean(eps):.2f} "
          f"({time.perf_counter() - t0:.0f} s)")
    print(f"| {'category':<22} | replans | EP loss [PDMS points] |")
    print(f"|{'-' * 24}|---------|-----------------------|")
    rows = []
    for cat, value in sorted(loss.items(), key=lambda kv: -kv[1]):
        print(f"| {cat:<22} | {count[cat]:7d} | {100 * value / total:21.2f} |")
        rows.append({"category": cat, "replans": count[cat], "points": 100 * value / total})
    print(f"| {'all':<22} | {total:7d} | {100 * sum(loss.values()) / total:21.2f} |")
    if args.json:
        results.write_record(args.json, "expert_ep_loss", {
            "suite": args.suite, "seed": args.seed, "replans": total,
            "mean_pdms": float(np.mean(pdms)), "mean_ep": float(np.mean(eps)),
            "points": 100 * sum(loss.values()) / total, "rows": rows}, meta)


if __name__ == "__main__":
    main()
