"""The expert's open-loop PDM score per split on a small generated dataset (issue 5's sanity
requirement: expert replay PDMS >= 0.95), and why a scene loses points.

Generates the dataset with `sng-world generate` once (reused when --data already holds one),
scores ExpertReplay against the PDM-Closed-style reference on every split, prints PDMS and the
sub-metrics per split; with --details, one row per scene whose expert PDMS is below --below:
the expert's NC / DAC / TTC / C / EP / progress, the reference's chosen proposal (index, PDMS,
NC, TTC, C, progress), the scene's speed limit and `conflict`, whether any object's box enters
the reference's path corridor (half width: ego + object half widths) ahead of the reference's
nose at some step within the 4 s (the lead vehicle a forecast-occupancy IDM would brake for).
Run: PYTHONPATH=python .venv/bin/python python/benchmarks/expert_pdms.py [--details]
     [--data DIR] [--splits val,test] [--json docs/results/expert_pdms.json]
     [--map MAP.net.xml --scenes 20 --scenes-per-map 5 --seed 0]  (a user map; per cause:
     sng-eval diagnose --data DIR --split all)
(--json writes a record for python/benchmarks/results.py.)
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import results
from sng.eval.data import load_scenes
from sng.eval.reference import ReferencePlanner
from sng.geometry import project_points

SPLITS = ("train", "val", "test")


def generate(out: Path, scenes: int, seed: int, duration_s: float,
             map_file: str | None = None, scenes_per_map: int = 2) -> None:
    cmd = [sys.executable, "-m", "sng.world.cli", "generate", "--out", str(out), "--scenes",
           str(scenes), "--seed", str(seed), "--workers", "1", "--scenes-per-map",
           str(scenes_per_map), "--duration", str(duration_s)]
    if map_file:
        cmd += ["--map", map_file]
    print("generating:", " ".join(cmd[1:]), flush=True)
    subprocess.run(cmd, check=True)


def path_conflict(ref: ReferencePlanner, scene, plan) -> bool:
    """Some object's box inside the chosen proposal's path corridor, ahead of its nose, at some
    simulated step (the reference's world poses, 10 Hz)."""
    ctx = ref.scorer.context(scene)
    poses = plan.result.world_poses[plan.best]                         # (T+1, 3)
    path = poses[:, :2]
    s_path = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    if len(ctx.obj_boxes) == 0 or s_path[-1] < 1.0:
        return False
    keep = np.concatenate([[True], np.diff(s_path) > 1e-6])
    line = path[keep]
    cfg = ref.scorer.config
    front = cfg.ego.rear_axle_to_center_m + 0.5 * cfg.ego.length_m
    for o in range(len(ctx.obj_boxes)):
        box = ctx.obj_boxes[o]
        present = np.isfinite(box[:, 0])
        if not present.any():
            continue
        s, lat = project_points(box[present, :2], line)
        half = 0.5 * (cfg.ego.width_m + box[present, 4])
        ahead = (s - 0.5 * box[present, 3]) > (s_path[present] + front)
        inside = (np.abs(lat) < half) & (s < s_path[-1])
        if (ahead & inside).any():
            return True
    return False


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=Path("/tmp/pdms_wd"),
                        help="dataset to score; generated there first when it has no manifest "
                             "(default /tmp/pdms_wd)")
    parser.add_argument("--scenes", type=int, default=6,
                        help="scenes to generate when --data has no dataset (default 6)")
    parser.add_argument("--seed", type=int, default=1, help="generation seed (default 1)")
    parser.add_argument("--duration", type=float, default=30.0,
                        help="[s] simulated time per generated scene (default 30)")
    parser.add_argument("--details", action="store_true",
                        help="also print one row per scene whose expert PDMS is below --below")
    parser.add_argument("--below", type=float, default=0.95,
                        help="[0, 1] PDMS under which --details lists a scene (default 0.95)")
    parser.add_argument("--splits", default=",".join(SPLITS),
                        help="comma-separated splits to score (default: all)")
    parser.add_argument("--json", type=Path, default=None, help="write a results record here")
    parser.add_argument("--map", default=None,
                        help="generate on this user map (sng-world generate --map) instead of "
                             "the built-in kinds, e.g. a network of the SUMO wheel's tools/game")
    parser.add_argument("--scenes-per-map", type=int, default=2,
                        help="scenes per shard of the generated dataset (default 2)")
    args = parser.parse_args()
    meta = results.start()
    if not (args.data / "manifest.json").is_file():
        generate(args.data, args.scenes, args.seed, args.duration, args.map,
                 args.scenes_per_map)
    record = {"dataset": str(args.data), "splits": {}}
    if args.map:
        record["map"] = Path(args.map).name
    print("| split | scenes | PDMS | NC | DAC | TTC | C | EP | s |")
    print("|---|---|---|---|---|---|---|---|---|")
    details = []
    for split in args.splits.split(","):
        t0 = time.perf_counter()
        try:
            scenes, _ = load_scenes(args.data, split)
        except ValueError as err:
            print(f"| {split} | 0 | ({err}) |")
            continue
        ref = ReferencePlanner()
        scored = ref.score_many_with_reference(scenes, [s.expert for s in scenes])
        refs = ref.plan_many(scenes)
        m = {k: 100 * np.mean([getattr(r, k)[0] for r in scored])
             for k in ("pdms", "nc", "dac", "ttc", "c", "ep")}
        record["splits"][split] = {"scenes": len(scenes), "seconds": time.perf_counter() - t0,
                                   **{k: v / 100 for k, v in m.items()}}
        print(f"| {split} | {len(scenes)} | {m['pdms']:.2f} | {m['nc']:.2f} | {m['dac']:.2f} | "
              f"{m['ttc']:.2f} | {m['c']:.2f} | {m['ep']:.2f} | "
              f"{time.perf_counter() - t0:.1f} |")
        for scene, r, p in zip(scenes, scored, refs):
            if r.pdms[0] < args.below:
                q, b = p.result, p.best
                details.append(
                    f"| {scene.scene_id} | {r.pdms[0]:.3f} | {r.nc[0]:.1f} | {r.dac[0]:.0f} | "
                    f"{r.ttc[0]:.0f} | {r.c[0]:.0f} | {r.ep[0]:.3f} | {r.progress_m[0]:.1f} | "
                    f"{b} | {q.pdms[b]:.3f} | {q.nc[b]:.1f} | {q.ttc[b]:.0f} | {q.c[b]:.0f} | "
                    f"{q.progress_m[b]:.1f} | {scene.speed_mps:.1f} | "
                    f"{scene.speed_limit_mps or float('nan'):.2f} | "
                    f"{int(path_conflict(ref, scene, p))} |")
    if args.details and details:
        print(f"\nScenes with expert PDMS < {args.below}:")
        print("| scene | PDMS | NC | DAC | TTC | C | EP | prog m | ref # | ref PDMS | ref NC | "
              "ref TTC | ref C | ref prog m | v m/s | limit m/s | conflict |")
        print("|" + "---|" * 17)
        print("\n".join(details))
    if args.json:
        results.write_record(args.json, "expert_pdms", record, meta)


if __name__ == "__main__":
    main()
