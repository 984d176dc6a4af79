"""Closed-loop simulation speed in the SUMO world, planner compute excluded (target >= 10x real
time). Baseline in the same run: the same route with camera rendering on (what a camera planner
costs the world). A last row drives the expert (its planning excluded too) over one route of each
staged event (a broken-down car to pass, a lead car braking hard).

Run: PYTHONPATH=python .venv/bin/python python/benchmarks/closed_loop.py [--routes N]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from sng.eval.closed_loop import SUITES, WorldExpert, run_route
from sng.eval.planners import ConstantVelocity


class _CameraConstantVelocity(ConstantVelocity):
    needs_image = True  # makes the world render the front camera each step


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--routes", type=int, default=2,
                        help="smoke-suite routes driven per world variant (default 2)")
    args = parser.parse_args()
    specs = SUITES["smoke"][: args.routes]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, planner in (("no camera", ConstantVelocity()),
                               ("camera rendered (baseline)", _CameraConstantVelocity())):
            sim = wall = plan = 0.0
            for spec in specs:
                r = run_route(spec, planner, Path(tmp))
                sim, wall, plan = sim + r.sim_time_s, wall + r.world_wall_s, plan + r.planner_wall_s
            rows.append((label, sim, wall, plan))
        staged = [next(s for s in SUITES["default"] if s.scenario == name)
                  for name in ("overtaking", "emergency_brake")]
        sim = wall = plan = 0.0
        for spec in staged:
            r = run_route(spec, WorldExpert(), Path(tmp))
            sim, wall, plan = sim + r.sim_time_s, wall + r.world_wall_s, plan + r.planner_wall_s
        rows.append(("expert, staged-event routes", sim, wall, plan))
    base = rows[1][1] / rows[1][2]
    print(f"closed loop, {len(specs)} smoke routes, constant-velocity planner")
    print(f"| {'world':<28} | {'sim s':>7} | {'world wall s':>12} | {'x real time':>11} | "
          f"{'vs baseline':>11} |")
    print(f"|{'-' * 30}|{'-' * 9}|{'-' * 14}|{'-' * 13}|{'-' * 13}|")
    for label, sim, wall, _ in rows:
        print(f"| {label:<28} | {sim:7.1f} | {wall:12.2f} | {sim / wall:11.1f} | "
              f"{sim / wall / base:10.2f}x |")


if __name__ == "__main__":
    main()
