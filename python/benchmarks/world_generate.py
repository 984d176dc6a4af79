"""End-to-end dataset generation speed (target: >= 20 samples/s per core; 20,000 samples in
< 15 min on 2 cores).

    .venv/bin/python python/benchmarks/world_generate.py [--scenes 6] [--duration 30]

Rows: the baseline (SUMO + expert simulation alone, no rendering or writing), then the whole
pipeline (simulation, rendering, JPEG, drivable area, SNG-core command, shard writing) on one
worker process and on every core. Prints the extrapolated time for 20,000 samples.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sng.world import maps
from sng.world.generate import GenerateConfig, generate
from sng.world.scene import SceneSpec, WorldCache, simulate


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=6)
    ap.add_argument("--duration", type=float, default=30.0, help="[s] per scene")
    args = ap.parse_args()
    cores = os.cpu_count() or 1
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        # baseline: simulation only, same maps and scenes as the 1-worker run
        cfg = GenerateConfig(scenes=args.scenes, seed=1, scenes_per_map=1,
                             max_duration_s=args.duration)
        from sng.world.generate import plan_tasks

        cache, frames_total, t0 = WorldCache(), 0, time.monotonic()
        for task in plan_tasks(cfg):
            path = str(maps.build_map(task.kind, task.map_seed, Path(tmp) / "m"))
            for seed in task.scene_seeds:
                _, _, frames, _ = simulate(SceneSpec(path, seed, max_duration_s=args.duration),
                                           cache)
                frames_total += max(len(frames) - 12, 0)  # frames that become samples
        rows.append(("baseline: simulation only, 1 process", frames_total,
                     time.monotonic() - t0, 1))
        for workers in sorted({1, cores}):
            out = Path(tmp) / f"w{workers}"
            cfg = GenerateConfig(scenes=args.scenes, seed=1, scenes_per_map=1,
                                 max_duration_s=args.duration, workers=workers)
            t0 = time.monotonic()
            m = generate(out, cfg, progress=False)
            rows.append((f"generate, {workers} worker(s)", m["samples"],
                         time.monotonic() - t0, workers))
            size = sum(p.stat().st_size for p in out.rglob("*.sng"))
            kb = size / max(m["samples"], 1) / 1e3
    base = rows[0][1] / rows[0][2]
    print(f"{'run':40s} {'samples':>8s} {'wall s':>8s} {'samples/s':>10s} {'/s/core':>8s} "
          f"{'x base':>7s}")
    for name, n, wall, w in rows:
        print(f"{name:40s} {n:8d} {wall:8.1f} {n / wall:10.1f} {n / wall / w:8.1f} "
              f"{n / wall / base:7.2f}")
    best = rows[-1][1] / rows[-1][2]
    print(f"disk: {kb:.1f} KB/sample -> 20,000 samples = {20000 * kb / 1e3:.0f} MB")
    print(f"20,000 samples on {cores} core(s): {20000 / best / 60:.1f} min (target < 15 min); "
          f"per core {rows[1][1] / rows[1][2]:.1f} samples/s (target >= 20)")


if __name__ == "__main__":
    main()
