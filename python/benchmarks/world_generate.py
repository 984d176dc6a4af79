"""End-to-end dataset generation speed (targets: >= 20 samples/s per core; the junction recipe's
50,000 samples in < 15 min on 2 cores).

    .venv/bin/python python/benchmarks/world_generate.py [--scenes 6] [--duration 30]
        [--recipe default|junctions] [--map MAP.net.xml] [--json OUT.json]

Rows: the baseline (SUMO + expert simulation alone, no rendering or writing, the same scenes),
then the whole pipeline (simulation, rendering both cameras, JPEG, drivable area, SNG-core
command, recovery samples for the junction recipe, shard writing) on one worker process and on
every core. Prints the extrapolated time for 20,000 (default recipe) or 50,000 (junctions)
samples. The junction recipe's scenes are those of its first maps (grids), so its rate is a
sample, not the mix of the full set: time the full command for that (README). With --map (the
default recipe), one more row: the same number of scenes on that user map, one worker, and its
rate against the built-in maps' one-worker rate in the same run (target >= 0.5x), by wall time
and by task CPU time (the machine is shared: CPU time is the steadier measure).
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
    ap.add_argument("--scenes", type=int, default=6, help="scenes per timed run (default 6)")
    ap.add_argument("--duration", type=float, default=30.0, help="[s] per scene")
    ap.add_argument("--recipe", default="default", choices=("default", "junctions"),
                    help="generation recipe timed (default: default)")
    ap.add_argument("--json", default=None, help="also write the rows and targets here")
    ap.add_argument("--map", default=None, help="also generate on this user map (1 worker)")
    args = ap.parse_args()
    if args.map and args.recipe != "default":
        ap.error("--map: the default recipe only")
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
            if workers == 1:
                cpu_rate = json.loads((out / "timing.json").read_text())["samples_per_cpu_s"]
        user = None
        if args.map:
            out = Path(tmp) / "user"
            t0 = time.monotonic()
            m = generate(out, GenerateConfig(**common, workers=1, map_file=args.map),
                         progress=False)
            wall = time.monotonic() - t0
            user_cpu = json.loads((out / "timing.json").read_text())["samples_per_cpu_s"]
            user = {"map": Path(args.map).name, "samples": m["samples"], "wall_s": wall,
                    "wall_ratio": (m["samples"] / wall) / (rows[0][1] / rows[0][2]),
                    "cpu_ratio": user_cpu / cpu_rate}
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
    if user:
        print(f"{'generate on ' + user['map'] + ', 1 worker':40s} {user['samples']:8d} "
              f"{user['wall_s']:8.1f} {user['samples'] / user['wall_s']:10.1f}")
        print(f"user map vs built-in maps, 1 worker: {user['wall_ratio']:.2f}x by wall time, "
              f"{user['cpu_ratio']:.2f}x by CPU time (target >= 0.5x)")
    print(f"disk: {kb:.1f} KB/sample -> {target_n:,} samples = {target_n * kb / 1e3:.0f} MB")
    print(f"{target_n:,} samples on {cores} core(s): {minutes:.1f} min (target < 15 min); "
          f"per core {rows[1][1] / rows[1][2]:.1f} samples/s (target >= 20)")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "recipe": args.recipe, "load_average": os.getloadavg(),
            "rows": [{"run": name, "samples": n, "wall_s": wall, "workers": w}
                     for name, n, wall, w in rows],
            "kb_per_sample": kb, "minutes_for_target": minutes, "target_samples": target_n,
            "user_map": user,
            "targets": {"per core >= 20 samples/s": rows[1][1] / rows[1][2] >= 20.0,
                        f"{target_n} samples < 15 min": minutes < 15.0,
                        **({"user map >= 0.5x built-in (CPU time)": user["cpu_ratio"] >= 0.5}
                           if user else {})}}, indent=1))


if __name__ == "__main__":
    main()
