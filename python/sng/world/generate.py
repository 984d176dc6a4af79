"""Parallel dataset generation: maps -> scenes -> shards, splits by map, manifest last.

Each map is one task (built, simulated, written as one shard) in a worker process: libsumo runs
one simulation per process. Splits never share a map: val and test maps are generated from their
own seeds and never seen in training.
"""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing as mp
import os
import shutil
import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

from sng.sample import TAGS

FORMAT_VERSION = 1
GENERATED_KINDS = ("grid", "roundabout", "highway")


@dataclass
class GenerateConfig:
    scenes: int = 40
    seed: int = 0
    scenes_per_map: int = 5
    vehicles: int = 80            # [-] background vehicles per simulation (capped by map size)
    max_duration_s: float = 60.0  # [s] per scene
    kinds: tuple[str, ...] = GENERATED_KINDS
    val_fraction: float = 0.1
    test_fraction: float = 0.1
    rear_camera: bool = False
    map_file: str | None = None   # a user map: every scene on it (splits then share it)
    workers: int = 0              # 0 = os.cpu_count()

    def __post_init__(self) -> None:
        if self.scenes < 1:
            raise ValueError(f"scenes must be >= 1, got {self.scenes}")
        if self.scenes_per_map < 1:
            raise ValueError(f"scenes_per_map must be >= 1, got {self.scenes_per_map}")
        for k in self.kinds:
            if k not in ("grid", "roundabout", "highway", "osm"):
                raise ValueError(f"kinds: unknown map kind {k!r}")


@dataclass
class MapTask:
    index: int
    split: str
    kind: str
    map_seed: int
    scene_seeds: list[int] = field(default_factory=list)


def plan_tasks(cfg: GenerateConfig) -> list[MapTask]:
    n_maps = math.ceil(cfg.scenes / cfg.scenes_per_map)
    n_test = max(1, round(cfg.test_fraction * n_maps)) if n_maps >= 3 else 0
    n_val = max(1, round(cfg.val_fraction * n_maps)) if n_maps >= 3 else 0
    tasks = []
    for i in range(n_maps):
        split = ("test" if i >= n_maps - n_test else
                 "val" if i >= n_maps - n_test - n_val else "train")
        kind = "user" if cfg.map_file else cfg.kinds[i % len(cfg.kinds)]
        first = i * cfg.scenes_per_map
        count = min(cfg.scenes_per_map, cfg.scenes - first)
        tasks.append(MapTask(i, split, kind, cfg.seed * 100003 + i,
                             [cfg.seed * 1000003 + first + j for j in range(count)]))
    return tasks


def _run_task(args: tuple[MapTask, GenerateConfig, str]) -> dict:
    task, cfg, out = args
    from sng.world import maps
    from sng.world.scene import SceneSpec, WorldCache, run_scene
    from sng.world.shards import ShardWriter

    out_dir = Path(out)
    map_dir = out_dir / "maps"
    if cfg.map_file:
        path = maps.load_user_map(cfg.map_file, map_dir)
    else:
        path = maps.build_map(task.kind, task.map_seed, map_dir)
    name = path.name.replace(".net.xml", "")
    cache = WorldCache()
    rel = f"{task.split}/shard-{task.index:05d}.sng"
    tags, commands, n_scenes, failures = Counter(), Counter(), 0, []
    t0 = time.monotonic()
    with ShardWriter(out_dir / rel) as writer:
        for seed in task.scene_seeds:
            spec = SceneSpec(str(path), seed, vehicles=cfg.vehicles,
                             max_duration_s=cfg.max_duration_s, rear_camera=cfg.rear_camera)
            try:
                samples = run_scene(spec, cache, name)
            except ValueError as err:  # e.g. a map where no route of the wanted length exists
                failures.append(f"scene {seed}: {err}")
                continue
            n_scenes += 1
            for s in samples:
                writer.add(s)
                tags.update(s.tags)
                commands[s.command] += 1
        count = len(writer)
    digest = hashlib.sha256((out_dir / rel).read_bytes()).hexdigest()
    return {"path": rel, "split": task.split, "map": name, "kind": task.kind,
            "map_path": f"maps/{path.name}",
            "map_seed": task.map_seed, "scenes": n_scenes, "samples": count, "sha256": digest,
            "tags": dict(tags), "commands": {str(k): v for k, v in commands.items()},
            "failures": failures, "seconds": time.monotonic() - t0}


def generate(out: str | Path, cfg: GenerateConfig, progress: bool = True) -> dict:
    """Generate a dataset into ``out``; returns the manifest (written last, atomically)."""
    out_dir = Path(out)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"{out_dir}: cannot create output folder ({err.strerror})") from None
    if not os.access(out_dir, os.W_OK):
        raise ValueError(f"{out_dir}: output folder is not writable")
    if cfg.map_file:
        from sng.world import maps
        from sng.world.network import RoadNetwork

        RoadNetwork(maps.load_user_map(cfg.map_file, out_dir / "maps"))  # fail early
    (out_dir / "manifest.json").unlink(missing_ok=True)
    for split in ("train", "val", "test"):
        shutil.rmtree(out_dir / split, ignore_errors=True)
        (out_dir / split).mkdir()
    (out_dir / "maps").mkdir(exist_ok=True)
    tasks = plan_tasks(cfg)
    workers = min(cfg.workers or os.cpu_count() or 1, len(tasks))
    t0 = time.monotonic()
    results = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=cfg.scenes, unit="scene", desc="sng-world generate")
    jobs = [(t, cfg, str(out_dir)) for t in tasks]
    if workers <= 1:
        it = map(_run_task, jobs)
        pool = None
    else:
        pool = mp.get_context("spawn").Pool(workers)
        it = pool.imap_unordered(_run_task, jobs)
    try:
        for r in it:
            results.append(r)
            if bar:
                bar.update(len(tasks[int(r["path"].split("-")[-1][:5])].scene_seeds))
    finally:
        if pool:
            pool.close()
            pool.join()
        if bar:
            bar.close()
    wall = time.monotonic() - t0
    results.sort(key=lambda r: r["path"])
    splits = {}
    for split in ("train", "val", "test"):
        rs = [r for r in results if r["split"] == split]
        splits[split] = {"samples": sum(r["samples"] for r in rs),
                         "scenes": sum(r["scenes"] for r in rs),
                         "maps": sorted({r["map"] for r in rs})}
    tag_hist = Counter()
    for r in results:
        tag_hist.update(r["tags"])
    cfg_dict = asdict(cfg)
    cfg_dict["kinds"] = list(cfg.kinds)
    del cfg_dict["workers"]  # parallelism does not change a byte of the output
    manifest = {
        "format_version": FORMAT_VERSION,
        "config": cfg_dict,
        "splits": splits,
        "samples": sum(r["samples"] for r in results),
        "tag_histogram": {t: tag_hist.get(t, 0) for t in TAGS},
        "shards": [{k: r[k] for k in ("path", "split", "map", "map_path", "kind", "map_seed",
                                      "scenes", "samples", "sha256", "failures")}
                   for r in results],
    }
    # timing is not part of the manifest (same seed -> same bytes); it goes to its own file
    (out_dir / "timing.json").write_text(json.dumps(
        {"wall_s": wall, "workers": workers,
         "samples_per_s": manifest["samples"] / max(wall, 1e-9),
         "per_shard_s": {r["path"]: r["seconds"] for r in results}}, indent=1))
    tmp = out_dir / "manifest.json.partial"
    tmp.write_text(json.dumps(manifest, indent=1, sort_keys=True))
    os.replace(tmp, out_dir / "manifest.json")
    return manifest
