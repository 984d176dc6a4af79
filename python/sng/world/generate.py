"""Parallel dataset generation: maps -> scenes -> shards, splits by map, manifest last.

Each task (one map's contiguous range of scene seeds) is built, simulated and written as one
shard in a worker process: libsumo runs one simulation per process. Splits never share a map:
val and test maps are generated from their own seeds and never seen in training.

Recipes (``GenerateConfig.recipe``):

- ``default``: ``ceil(scenes / scenes_per_map)`` maps cycling through ``kinds``, one task per
  map, the last maps for test and val, every 2 Hz frame a sample (the team's first datasets).
- ``junctions``: the training set made for junctions: the fixed map list ``JUNCTION_MAPS`` (45
  training maps of every kind, OSM areas included; 4 val and 4 test maps of their own), scenes
  dealt round-robin over the maps, ``sampling.Sampling`` (balanced by maneuver, recovery
  samples), the narrow camera.
- ``benchmark``: junction-rich scenes on maps no training recipe uses (generated maps from the
  reserved seed range [2^30, 2^31), OSM areas ``BENCHMARK_OSM_AREAS``), all in split ``test``,
  sampled like ``junctions`` but without recovery samples.

A run can be split over machines: ``shard_index``/``num_shards`` runs tasks shard_index,
shard_index + num_shards, ... and writes ``part.json`` instead of ``manifest.json``;
``merge(out, parts)`` checks that the parts are complete and alike, gathers their shards and maps
and writes the manifest a single run would have written (same bytes).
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

from tqdm import tqdm

from sng.sample import MANEUVER_TAGS, TAGS
from sng.world import maps
from sng.world.camera import FRONT_NARROW_CAMERA
from sng.world.network import RoadNetwork
from sng.world.sampling import BENCHMARK_SAMPLING, Sampling, check_families
from sng.world.scene import SceneSpec, WorldCache, run_scene
from sng.world.shards import FORMAT_VERSION, ShardWriter

GENERATED_KINDS = ("grid", "roundabout", "highway")
RECIPES = ("default", "junctions", "benchmark")
SPLITS = ("train", "val", "test")

# The junction recipe's maps per split: a count of generated maps per kind, or the OSM areas
# (sng.world.maps.OSM_AREAS) by name. Val, test and the benchmark each have areas of their own.
TRAIN_OSM_AREAS = ("helsinki_r0c0", "helsinki_r0c1", "helsinki_r1c0", "test_r0c0", "test_r0c1",
                   "test_r1c0", "test_r1c2", "test_r2c1", "test_r2c2")
JUNCTION_MAPS = {
    "train": {"grid": 14, "roundabout": 14, "highway": 8, "osm": TRAIN_OSM_AREAS},
    "val": {"grid": 1, "roundabout": 1, "highway": 1, "osm": ("test_r2c0",)},
    "test": {"grid": 1, "roundabout": 1, "highway": 1, "osm": ("helsinki_r2c1",)},
}
BENCHMARK_OSM_AREAS = ("helsinki_r1c1", "test_r1c1", "test_r0c2")
BENCHMARK_MAPS = {"test": {"grid": 4, "roundabout": 4, "osm": BENCHMARK_OSM_AREAS}}
# seeds of generated maps: the training recipes draw them in [0, 2^30), the benchmark in
# [2^30, 2^31) (both inside SUMO's int range), so no benchmark map is ever trained on
SEED_RANGE = 1 << 30
# |lateral offset of the expert at 4 s| histogram bin edges [m] (manifest)
LATERAL_BINS_M = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0, math.inf)


@dataclass
class GenerateConfig:
    scenes: int = 40
    seed: int = 0
    scenes_per_map: int = 5       # default recipe: scenes per map (= per shard)
    vehicles: int = 80            # [-] background vehicles per simulation (capped by map size)
    max_duration_s: float = 60.0  # [s] per scene
    kinds: tuple[str, ...] | None = None  # None: GENERATED_KINDS (default recipe), else all four
    val_fraction: float = 0.1
    test_fraction: float = 0.1
    rear_camera: bool = False
    # a user map (file) or a folder of them (sng.world.maps.user_map_files): every scene on them;
    # splits share one map when there are fewer than 3, else val and test get maps of their own
    map_file: str | None = None
    workers: int = 0              # 0 = os.cpu_count()
    recipe: str = "default"       # RECIPES
    narrow_camera: bool = True    # render camera.FRONT_NARROW_CAMERA into every sample
    scenes_per_shard: int = 6     # junctions / benchmark: scenes per task (= per shard)
    shard_index: int = 0          # this machine's part of a split run ...
    num_shards: int = 1           # ... of this many (1: the whole run, manifest written)
    min_route_m: float = 250.0    # [m] route length of a scene, at least ...
    max_route_m: float = 900.0    # [m] ... and at most (short maps: down to min / 2)
    families: tuple[str, ...] | None = None  # scene families (sampling.SCENE_FAMILIES); None: any

    def __post_init__(self) -> None:
        if self.kinds is None:
            self.kinds = (GENERATED_KINDS if self.recipe == "default"
                          else (*GENERATED_KINDS, "osm"))
        self.kinds = tuple(self.kinds)
        if self.scenes < 1:
            raise ValueError(f"scenes must be >= 1, got {self.scenes}")
        if self.scenes_per_map < 1:
            raise ValueError(f"scenes_per_map must be >= 1, got {self.scenes_per_map}")
        if self.scenes_per_shard < 1:
            raise ValueError(f"scenes_per_shard must be >= 1, got {self.scenes_per_shard}")
        for k in self.kinds:
            if k not in ("grid", "roundabout", "highway", "osm"):
                raise ValueError(f"kinds: unknown map kind {k!r}")
        if self.recipe not in RECIPES:
            raise ValueError(f"recipe: unknown {self.recipe!r}; known: {RECIPES}")
        if self.recipe != "default" and self.map_file:
            raise ValueError(f"recipe {self.recipe!r} uses its own maps: map_file must be None, "
                             f"got {self.map_file!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        if not (math.isfinite(self.min_route_m) and math.isfinite(self.max_route_m)
                and 0.0 < self.min_route_m <= self.max_route_m):
            raise ValueError(f"min_route_m, max_route_m: need 0 < min <= max (finite), got "
                             f"{self.min_route_m} and {self.max_route_m}")
        self.families = check_families(self.families)
        if self.num_shards < 1 or not 0 <= self.shard_index < self.num_shards:
            raise ValueError(f"shard_index must be in [0, num_shards), num_shards >= 1; got "
                             f"shard_index {self.shard_index}, num_shards {self.num_shards}")

    def identity(self) -> dict:
        """The fields that decide the dataset's content (the manifest's ``config``)."""
        d = asdict(self)
        d["kinds"] = list(self.kinds)
        d["families"] = list(self.families) if self.families else None
        for k in ("workers", "shard_index", "num_shards"):
            del d[k]  # parallelism and the split over machines change no byte of the output
        return d


@dataclass
class MapTask:
    index: int
    split: str
    kind: str
    map_seed: int | None          # generated kinds; None for an OSM area
    scene_seeds: list[int] = field(default_factory=list)
    area: str | None = None       # OSM area name (maps.OSM_AREAS)
    map_file: str | None = None   # the user map of kind "user" (GenerateConfig.map_file)


def _hashed(*parts: object, modulo: int = SEED_RANGE) -> int:
    digest = hashlib.sha256(":".join(str(p) for p in parts).encode()).digest()
    return int.from_bytes(digest[:8], "little") % modulo


def _recipe_maps(cfg: GenerateConfig) -> list[tuple[str, str, int | None, str | None]]:
    """(split, kind, map seed, OSM area) of every map of a junctions / benchmark recipe."""
    table = JUNCTION_MAPS if cfg.recipe == "junctions" else BENCHMARK_MAPS
    offset = SEED_RANGE if cfg.recipe == "benchmark" else 0
    out = []
    for split in SPLITS:
        for kind, what in table.get(split, {}).items():
            if kind not in cfg.kinds:
                continue
            if kind == "osm":
                out += [(split, kind, None, area) for area in what]
            else:
                out += [(split, kind, offset + _hashed(cfg.recipe, cfg.seed, split, kind, i),
                         None) for i in range(what)]
    if not out:
        raise ValueError(f"kinds {list(cfg.kinds)}: recipe {cfg.recipe!r} has no map of them")
    return out


def plan_tasks(cfg: GenerateConfig) -> list[MapTask]:
    if cfg.recipe != "default":
        return _plan_recipe(cfg)
    n_maps = math.ceil(cfg.scenes / cfg.scenes_per_map)
    user = [str(f) for f in maps.user_map_files(cfg.map_file)] if cfg.map_file else []
    tasks = []
    for i in range(n_maps):
        if len(user) >= 3:  # a folder of maps: task i on map i mod K, splits by map
            split = _split_of(i % len(user), len(user), cfg)
        else:               # generated maps, one per task; or one or two user maps shared
            split = _split_of(i, n_maps, cfg)
        kind = "user" if cfg.map_file else cfg.kinds[i % len(cfg.kinds)]
        first = i * cfg.scenes_per_map
        count = min(cfg.scenes_per_map, cfg.scenes - first)
        tasks.append(MapTask(i, split, kind, cfg.seed * 100003 + i,
                             [cfg.seed * 1000003 + first + j for j in range(count)],
                             map_file=user[i % len(user)] if user else None))
    return tasks


def _split_of(i: int, n: int, cfg: GenerateConfig) -> str:
    """The split of item i of n (maps, or tasks): the last test_fraction x n (at least 1) test,
    the val_fraction x n before them val, the rest train; all train when n < 3."""
    n_test = max(1, round(cfg.test_fraction * n)) if n >= 3 else 0
    n_val = max(1, round(cfg.val_fraction * n)) if n >= 3 else 0
    return "test" if i >= n - n_test else "val" if i >= n - n_test - n_val else "train"


def _plan_recipe(cfg: GenerateConfig) -> list[MapTask]:
    """Scenes dealt round-robin over the recipe's maps; each map's scenes in tasks of
    ``scenes_per_shard``. Scene seeds: a hashed base (< 2^29) + the scene's number."""
    maps_ = _recipe_maps(cfg)
    base = _hashed(cfg.recipe, cfg.seed, "scenes", modulo=SEED_RANGE >> 1)
    per_map: list[list[int]] = [[] for _ in maps_]
    for j in range(cfg.scenes):
        per_map[j % len(maps_)].append(base + j)
    tasks = []
    for (split, kind, seed, area), seeds in zip(maps_, per_map):
        for a in range(0, len(seeds), cfg.scenes_per_shard):
            tasks.append(MapTask(len(tasks), split, kind, seed, seeds[a:a + cfg.scenes_per_shard],
                                 area))
    return tasks


def _build_task_map(task: MapTask, cfg: GenerateConfig, map_dir: Path) -> Path:
    """The task's network in ``map_dir``, built once: into a private folder, then renamed into
    place (atomic), so that tasks of one map running at once never see a half-written file."""
    if task.map_file:  # copied / converted once before the tasks (_prepare): reused here
        return maps.load_user_map(task.map_file, map_dir)
    name = (f"osm_{task.area}.net.xml" if task.area else
            None if task.kind == "osm" else f"{task.kind}_{task.map_seed}.net.xml")
    if name and (map_dir / name).is_file():
        return map_dir / name
    tmp = map_dir / f".build-{os.getpid()}-{task.index}"
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        built = (maps.build_osm_area(task.area, tmp) if task.area else
                 maps.build_map(task.kind, task.map_seed, tmp))
        final = map_dir / built.name
        os.replace(built, final)
        return final
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def lateral_bin(y: float) -> int:
    a = abs(y)
    return next(i for i in range(len(LATERAL_BINS_M) - 1) if a < LATERAL_BINS_M[i + 1])


def _run_task(args: tuple[MapTask, GenerateConfig, str]) -> dict:
    task, cfg, out = args
    out_dir = Path(out)
    path = _build_task_map(task, cfg, out_dir / "maps")
    name = path.name.replace(".net.xml", "")
    sampling = (None if cfg.recipe == "default" else
                Sampling() if cfg.recipe == "junctions" else BENCHMARK_SAMPLING)
    cache = WorldCache()
    rel = f"{task.split}/shard-{task.index:05d}.sng"
    tags, commands, mtags, lateral = Counter(), Counter(), Counter(), Counter()
    branches: dict[str, set] = {t: set() for t in MANEUVER_TAGS}
    n_scenes, failures = 0, []
    t0, c0 = time.monotonic(), _cpu_s()
    with ShardWriter(out_dir / rel) as writer:
        for seed in task.scene_seeds:
            spec = SceneSpec(str(path), seed, vehicles=cfg.vehicles,
                             max_duration_s=cfg.max_duration_s, rear_camera=cfg.rear_camera,
                             narrow_camera=FRONT_NARROW_CAMERA if cfg.narrow_camera else None,
                             sampling=sampling, min_route_m=cfg.min_route_m,
                             max_route_m=cfg.max_route_m, families=cfg.families)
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
                mtags[s.maneuver_tag] += 1
                if s.recovery_offset is None:
                    lateral[lateral_bin(float(s.future[-1, 1]))] += 1
                    # a decided branch: the expert drove into this maneuver's junction
                    if s.maneuver_tag != "lane_follow" and s.next_maneuver_distance_m <= 0.0:
                        branches[s.maneuver_tag].add((s.scene_id, float(s.next_maneuver[0])))
        count = len(writer)
    digest = hashlib.sha256((out_dir / rel).read_bytes()).hexdigest()
    return {"task": task.index, "path": rel, "split": task.split, "map": name, "kind": task.kind,
            "map_path": f"maps/{path.name}",
            "map_seed": task.map_seed, "scenes": n_scenes, "samples": count, "sha256": digest,
            "tags": dict(tags), "commands": {str(k): v for k, v in commands.items()},
            "maneuver_tags": dict(mtags), "lateral": {str(k): v for k, v in lateral.items()},
            "branches": {t: len(v) for t, v in branches.items()},
            "failures": failures, "seconds": time.monotonic() - t0,
            "cpu_s": _cpu_s() - c0}


def _cpu_s() -> float:
    """CPU seconds of this process and of the tool runs it waited for (netconvert & co)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _prepare(out_dir: Path, cfg: GenerateConfig) -> None:
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"{out_dir}: cannot create output folder ({err.strerror})") from None
    if not os.access(out_dir, os.W_OK):
        raise ValueError(f"{out_dir}: output folder is not writable")
    map_dir = out_dir / "maps"
    user_inside = cfg.map_file and Path(cfg.map_file).resolve().is_relative_to(map_dir.resolve())
    if not user_inside:  # maps are reused by name within a run: none may be left from another
        shutil.rmtree(map_dir, ignore_errors=True)
    for src in maps.user_map_files(cfg.map_file) if cfg.map_file else []:
        # into maps/ (evaluation reads it there), checked before any task
        net = maps.load_user_map(src, map_dir)
        try:
            RoadNetwork(net)
        except ValueError:
            if net.resolve() != src.resolve():
                net.unlink(missing_ok=True)
            raise
    for stale in ("manifest.json", "part.json"):
        (out_dir / stale).unlink(missing_ok=True)
    for split in SPLITS:
        shutil.rmtree(out_dir / split, ignore_errors=True)
        (out_dir / split).mkdir()
    (out_dir / "maps").mkdir(exist_ok=True)


def generate(out: str | Path, cfg: GenerateConfig, progress: bool = True) -> dict:
    """Generate a dataset (or, with num_shards > 1, one part of it) into ``out``; returns the
    manifest (written last, atomically), or the part's record (``part.json``)."""
    out_dir = Path(out)
    _prepare(out_dir, cfg)
    tasks = [t for t in plan_tasks(cfg) if t.index % cfg.num_shards == cfg.shard_index]
    workers = max(1, min(cfg.workers or os.cpu_count() or 1, len(tasks)))
    t0, c0 = time.monotonic(), time.process_time()
    results = []
    bar = None
    if progress:
        bar = tqdm(total=sum(len(t.scene_seeds) for t in tasks), unit="scene",
                   desc="sng-world generate")
    by_index = {t.index: t for t in tasks}
    jobs = [(t, cfg, str(out_dir)) for t in tasks]
    pool = None
    if workers <= 1:
        it = map(_run_task, jobs)
    else:
        pool = mp.get_context("spawn").Pool(workers)
        it = pool.imap_unordered(_run_task, jobs)
    try:
        for r in it:
            results.append(r)
            if bar:
                bar.update(len(by_index[r["task"]].scene_seeds))
    finally:
        if pool:
            pool.close()
            pool.join()
        if bar:
            bar.close()
    wall = time.monotonic() - t0
    results.sort(key=lambda r: r["task"])
    samples = sum(r["samples"] for r in results)
    cpu = sum(r["cpu_s"] for r in results)
    timing = {"wall_s": wall, "workers": workers, "samples": samples,
              "samples_per_s": samples / max(wall, 1e-9),
              # CPU seconds the tasks took (simulation included: libsumo runs in-process), and
              # the wall time this would take with every worker on a core of its own
              "task_cpu_s": cpu, "samples_per_cpu_s": samples / max(cpu, 1e-9),
              "wall_s_if_idle": cpu / workers, "load_average": os.getloadavg(),
              "parent_cpu_s": time.process_time() - c0,
              "per_shard_s": {r["path"]: r["seconds"] for r in results}}
    if cfg.num_shards > 1:
        part = {"format_version": FORMAT_VERSION, "config": cfg.identity(),
                "part": {"index": cfg.shard_index, "count": cfg.num_shards},
                "tasks": sorted(by_index), "results": results, "timing": timing}
        _write_json(out_dir / "part.json", part)
        return part
    # timing is not part of the manifest (same seed -> same bytes); it goes to its own file
    (out_dir / "timing.json").write_text(json.dumps(timing, indent=1))
    _check_samples(results, cfg)
    manifest = build_manifest(cfg.identity(), results)
    _write_json(out_dir / "manifest.json", manifest)
    return manifest


MAX_FAILURES_SHOWN = 3  # scene failures quoted in the error of a dataset without samples


def _check_samples(results: list[dict], cfg: GenerateConfig | dict) -> None:
    """A dataset without a sample is an error (no manifest is written): the message counts the
    scenes and quotes the first failures (e.g. no route of the wanted length on a user map)."""
    if sum(r["samples"] for r in results):
        return
    failures = [f for r in results for f in r["failures"]]
    scenes = sum(len(r["failures"]) + r["scenes"] for r in results)
    where = (f"map {cfg.map_file}" if isinstance(cfg, GenerateConfig) and cfg.map_file
             else f"{len(results)} shards")
    if failures:
        reason = "; ".join(failures[:MAX_FAILURES_SHOWN]) + (
            f"; ... ({len(failures)} failures in all)" if len(failures) > MAX_FAILURES_SHOWN
            else "")
    else:
        reason = "the scenes ran but recorded no frame (raise --duration)"
    raise ValueError(f"no samples: {scenes} scenes on {where} gave none: {reason}")


def _write_json(path: Path, obj: dict) -> None:
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(json.dumps(obj, indent=1, sort_keys=True))
    os.replace(tmp, path)


def build_manifest(config: dict, results: list[dict]) -> dict:
    """The dataset's manifest from its config and the per-shard results (in task order)."""
    splits = {}
    for split in SPLITS:
        rs = [r for r in results if r["split"] == split]
        splits[split] = {"samples": sum(r["samples"] for r in rs),
                         "scenes": sum(r["scenes"] for r in rs),
                         "maps": sorted({r["map"] for r in rs})}
    tag_hist, man_hist, lat_hist, branches = Counter(), Counter(), Counter(), Counter()
    for r in results:
        tag_hist.update(r["tags"])
        man_hist.update(r["maneuver_tags"])
        lat_hist.update(r["lateral"])
        branches.update(r["branches"])
    edges = LATERAL_BINS_M
    return {
        "format_version": FORMAT_VERSION,
        "config": config,
        "splits": splits,
        "samples": sum(r["samples"] for r in results),
        "tag_histogram": {t: tag_hist.get(t, 0) for t in TAGS},
        "maneuver_histogram": {t: man_hist.get(t, 0) for t in MANEUVER_TAGS},
        # the expert's own samples (recovery samples left out)
        "lateral_offset_4s_histogram": {
            f"{edges[i]:g}-{edges[i + 1]:g} m": lat_hist.get(str(i), 0)
            for i in range(len(edges) - 1)},
        "decided_branches": {t: branches.get(t, 0) for t in MANEUVER_TAGS
                             if t != "lane_follow"},
        "shards": [{k: r[k] for k in ("path", "split", "map", "map_path", "kind", "map_seed",
                                      "scenes", "samples", "sha256", "failures")}
                   for r in results],
    }


def merge(out: str | Path, parts: list[str | Path]) -> dict:
    """Merge the parts of a split run (each a folder with ``part.json``) into ``out``: checks
    that they share one config and together hold every task once, copies their shards (sha256
    checked) and maps, and writes the manifest a single run writes. ``out`` may be one of the
    parts. Returns the manifest."""
    out_dir = Path(out)
    if not parts:
        raise ValueError("merge: no parts given")
    records = []
    for p in parts:
        f = Path(p) / "part.json"
        if not f.is_file():
            raise ValueError(f"{f}: no part record (not a part of a split run, or unfinished)")
        records.append((Path(p), json.loads(f.read_text())))
    config, count = records[0][1]["config"], records[0][1]["part"]["count"]
    seen: dict[int, Path] = {}
    for p, rec in records:
        if rec.get("format_version") != FORMAT_VERSION:
            raise ValueError(f"{p}: part of format_version {rec.get('format_version')}, this "
                             f"tool writes {FORMAT_VERSION} (regenerate the part)")
        if rec["config"] != config:
            diff = sorted(k for k in config if rec["config"].get(k) != config[k])
            raise ValueError(f"{p}: part of another run (config differs in {diff})")
        if rec["part"]["count"] != count:
            raise ValueError(f"{p}: part of a run split {rec['part']['count']} ways, not {count}")
        i = rec["part"]["index"]
        if i in seen:
            raise ValueError(f"{p}: part {i} given twice (also {seen[i]})")
        seen[i] = p
    missing = sorted(set(range(count)) - set(seen))
    if missing:
        raise ValueError(f"merge: parts {missing} of {count} missing")
    cfg = GenerateConfig(**{**config, "kinds": tuple(config["kinds"])})
    expected = {t.index for t in plan_tasks(cfg)}
    results = [r for _, rec in records for r in rec["results"]]
    got = [r["task"] for r in results]
    if sorted(got) != sorted(expected):
        raise ValueError(f"merge: tasks {sorted(expected - set(got))} missing or duplicated "
                         f"(parts hold {len(got)} of {len(expected)})")
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "manifest.json").unlink(missing_ok=True)
    for split in SPLITS:
        (out_dir / split).mkdir(exist_ok=True)
    (out_dir / "maps").mkdir(exist_ok=True)
    for p, rec in records:
        same = p.resolve() == out_dir.resolve()
        for r in rec["results"]:
            src = p / r["path"]
            data = src.read_bytes()
            if hashlib.sha256(data).hexdigest() != r["sha256"]:
                raise ValueError(f"{src}: sha256 differs from its part record (damaged copy)")
            if not same:
                shutil.copyfile(src, out_dir / r["path"])
                dst_map = out_dir / r["map_path"]
                if not dst_map.is_file():
                    shutil.copyfile(p / r["map_path"], dst_map)
    results.sort(key=lambda r: r["task"])
    timing = {"parts": {str(rec["part"]["index"]): rec["timing"] for _, rec in records},
              "wall_s_max": max(rec["timing"]["wall_s"] for _, rec in records),
              "samples": sum(r["samples"] for r in results)}
    (out_dir / "timing.json").write_text(json.dumps(timing, indent=1))
    _check_samples(results, cfg)
    manifest = build_manifest(config, results)
    _write_json(out_dir / "manifest.json", manifest)
    return manifest
