"""End-to-end dataset generation speed (targets: >= 20 samples/s per core; the junction recipe's
50,000 samples in < 15 min on 2 cores).

    .venv/bin/python python/benchmarks/world_generate.py [--scenes 6] [--duration 30]
        [--recipe default|junctions] [--json OUT.json]

Rows: the baseline (SUMO + expert simulation alone, no rendering or writing, the same scenes),
then the whole pipeline (simulation, rendering both cameras, JPEG, drivable area, SNG-core
command, recovery samples for the junction recipe, shard writing) on one worker process and on
every core. Prints the extrapolated time for 20,000 (default recipe) or 50,000 (junctions)
samples. The junction recipe's scenes are those of its first maps (grids), so its rate is a
sample, not the mix of the full set: time the full command for that (README).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sng.world.generate import GenerateConfig, _build_task_map, generate, plan_tasks
from sng.world.sampling import Sampling
from sng.world.scene import SceneSpec, WorldCache, simulate


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=6)
    ap.add_argument("--duration", type=float, default=30.0, help="[s] per scene")
    ap.add_argument("--recipe", default="default", choices=("default", "junctions"))
    ap.add_argument("--json", default=None, help="also write the rows and targets here")
    args = ap.parse_args()
    cores = os.cpu_count() or 1
    target_n = 20000 if args.recipe == "default" else 50000
    common = {"scenes": args.scenes, "seed": 1, "scenes_per_map": 1,
              "max_duration_s": args.duration, "recipe": args.recipe, "scenes_per_shard": 1}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cfg = GenerateConfig(**common)
        sampling = Sampling() if args.recipe == "junctions" else None
        paths = [_build_task_map(t, cfg, Path(tmp) / "m") for t in plan_tasks(cfg)]
        cache, t0 = WorldCache(), time.monotonic()
        for task, path in zip(plan_tasks(cfg), paths):
            for seed in task.scene_seeds:
                simulate(SceneSpec(str(path), seed, max_duration_s=args.duration,
                                   sampling=sampling), cache)
        sim_wall = time.monotonic() - t0
        for workers in sorted({1, cores}):
            out = Path(tmp) / f"w{workers}"
            t0 = time.monotonic()
            m = generate(out, GenerateConfig(**common, workers=workers), progress=False)
            rows.append((f"generate, {workers} worker(s)", m["samples"],
                         time.monotonic() - t0, workers))
            size = sum(p.stat().st_size for p in out.rglob("*.sng"))
            kb = size / max(m["samples"], 1) / 1e3
    # the baseline: the same scenes' samples, at the speed of their simulation alone
    rows.insert(0, ("baseline: simulation only, 1 process", rows[0][1], sim_wall, 1))
    base = rows[0][1] / rows[0][2]
    print(f"{'run':40s} {'samples':>8s} {'wall s':>8s} {'samples/s':>10s} {'/s/core':>8s} "
          f"{'x base':>7s}")
    for name, n, wall, w in rows:
        print(f"{name:40s} {n:8d} {wall:8.1f} {n / wall:10.1f} {n / wall / w:8.1f} "
              f"{n / wall / base:7.2f}")
    best = rows[-1][1] / rows[-1][2]
    minutes = target_n / best / 60
    print(f"disk: {kb:.1f} KB/sample -> {target_n:,} samples = {target_n * kb / 1e3:.0f} MB")
    print(f"{target_n:,} samples on {cores} core(s): {minutes:.1f} min (target < 15 min); "
          f"per core {rows[1][1] / rows[1][2]:.1f} samples/s (target >= 20)")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "recipe": args.recipe, "load_average": os.getloadavg(),
            "rows": [{"run": name, "samples": n, "wall_s": wall, "workers": w}
                     for name, n, wall, w in rows],
            "kb_per_sample": kb, "minutes_for_target": minutes, "target_samples": target_n,
            "targets": {"per core >= 20 samples/s": rows[1][1] / rows[1][2] >= 20.0,
                        f"{target_n} samples < 15 min": minutes < 15.0}}, indent=1))


if __name__ == "__main__":
    main()
