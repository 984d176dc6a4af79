"""Scenes for open-loop evaluation from a dataset written by the world (sng-world).

A sample carries what it is scored against (dataset format 2): ``Sample.map_id``, the
content-hash id of the SUMO network it was recorded on (a file in the dataset's ``maps/``,
``sng.world.dataset.map_file``), and ``Sample.speed_limit_mps``, its ego lane's limit recorded by
the world (the reference planner's target speeds; PDM-Closed reads it from the map). Its scene
(``scoring_scene``) holds the drivable area and lanes of that map out to SCORING_RADIUS_M, as
NAVSIM's scene holds a map handle: a sample keeps only the drivable parts that reach into a
60 m square around the ego (sng.world.scene.LOCAL_RADIUS_M), and a 4 s plan at highway speed
(22 m/s: 88 m) leaves it, so DAC failed every fast plan, the expert's included.

Datasets of format 1 (written before samples carried these) still load, upgraded as they are
read (``legacy_fields``): the map from the manifest's shard ``map_path``, the limit from the
lane of the sample's ``lanes`` nearest the ego whose direction is within 90 deg of its heading.
Regenerate a dataset to score it the one way new data is scored."""

from __future__ import annotations

import bisect
import math
import sys
import xml.etree.ElementTree as ET
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sng.eval.scene import Scene
from sng.geometry import project_points, resample_polyline, wrap_angle
from sng.sample import Sample
from sng.world import maps
from sng.world.dataset import SPLITS, SampleDataset, load_manifest, map_file
from sng.world.network import RoadNetwork
from sng.world.shards import FORMAT_VERSION

# [m] half size of the square around the ego whose map the score sees: 4 s at 40 m/s plus the
# ego's length and the tracker's overshoot.
SCORING_RADIUS_M = 170.0


@lru_cache(maxsize=4)
def road_network(net_path: Path):
    """The world's RoadNetwork of a SUMO .net.xml file (cached: ~0.3 s to read)."""
    return RoadNetwork(net_path)


@lru_cache(maxsize=16)
def lane_speed_limits(net_path: Path) -> dict[str, float]:
    """Speed limit [m/s] of every lane (internal ones included) of a SUMO .net.xml file
    (format-1 datasets: legacy_fields)."""
    out: dict[str, float] = {}
    for _, el in ET.iterparse(net_path):
        if el.tag == "lane" and el.get("id") is not None and el.get("speed") is not None:
            out[el.get("id")] = float(el.get("speed"))
    return out


def ego_lane_speed_limit(sample: Sample, limits: dict[str, float]) -> float | None:
    """Speed limit [m/s] of the ego's lane as format-1 datasets read it (legacy_fields): among
    the sample's lanes with a known limit, the one nearest the ego (rear axle) whose direction
    there is within 90 deg of the ego's heading; None when there is none."""
    x, y, yaw = (float(v) for v in sample.ego_pose)
    best, limit = math.inf, None
    for lane, lane_id in zip(sample.lanes, sample.lane_ids):
        lane = np.asarray(lane, float)
        if lane_id not in limits or len(lane) < 2 or not np.any(np.ptp(lane, axis=0) > 0):
            continue  # unknown, or a SUMO lane shape of one repeated point (bs3d)
        s, lat = project_points(np.array([[x, y]]), lane)
        tangent = resample_polyline(lane, s)[0, 2]
        if abs(float(wrap_angle(tangent - yaw))) >= math.pi / 2:
            continue
        if abs(float(lat[0])) < best:
            best, limit = abs(float(lat[0])), limits[lane_id]
    return limit


DEFAULT_SPLIT = "val"


def _split_counts(manifest: dict) -> dict[str, int]:
    """Samples per split (in SPLITS order) of a dataset's manifest."""
    return {k: sum(int(s["samples"]) for s in manifest["shards"] if s["split"] == k)
            for k in SPLITS}


def _with_data(counts: dict[str, int]) -> str:
    have = [f"{k} ({n} samples)" for k, n in counts.items() if n]
    return ", ".join(have) if have else "none"


def choose_split(root: Path, split: str | None) -> tuple[str, str | None]:
    """The split to evaluate and a note for the user (None: nothing to say). ``split`` None
    (not asked for): DEFAULT_SPLIT when it has samples, else the only split that has (a dataset
    on one user map puts every scene in train), else an error naming the splits with data. An
    asked-for split without samples is an error naming those that have."""
    if split is not None and split not in SPLITS:
        raise ValueError(f"--split: unknown {split!r}; known: {SPLITS}")
    counts = _split_counts(load_manifest(root))
    if split is not None:
        if not counts[split]:
            raise ValueError(f"{root}: split {split!r} has no samples; splits with samples: "
                             f"{_with_data(counts)}")
        return split, None
    if counts[DEFAULT_SPLIT]:
        return DEFAULT_SPLIT, None
    have = [k for k, n in counts.items() if n]
    if len(have) == 1:
        return have[0], (f"{root}: split {DEFAULT_SPLIT!r} (the default) has no samples; "
                         f"evaluating {have[0]!r}, the only split with samples "
                         f"({counts[have[0]]})")
    raise ValueError(f"{root}: split {DEFAULT_SPLIT!r} (the default) has no samples; pass "
                     f"--split, splits with samples: {_with_data(counts)}")


def scoring_scene(sample: Sample, net_path: Path) -> Scene:
    """The Scene a sample is scored on: the drivable area and lanes of its map (``net_path``,
    the file its map_id references) out to SCORING_RADIUS_M, its ego lane's speed limit."""
    if sample.speed_limit_mps is None:
        raise ValueError(f"sample {sample.scene_id}@{sample.t:.1f}: no speed_limit_mps (a "
                         "sample of dataset format 2 carries it)")
    rn = road_network(net_path)
    x, y = (float(v) for v in sample.ego_pose[:2])
    lanes = rn.lanes_near(x, y, SCORING_RADIUS_M)
    return replace(Scene.from_sample(sample),
                   drivable_area=rn.local_drivable(x, y, SCORING_RADIUS_M),
                   lanes=[g.shape for g in lanes], lane_ids=[g.lane_id for g in lanes],
                   speed_limit_mps=float(sample.speed_limit_mps))


def legacy_fields(sample: Sample, root: Path, shard: dict) -> Sample:
    """A sample of a format-1 dataset with the fields format 2 records: map_id of the shard's
    ``map_path`` (the manifest), speed_limit_mps from ego_lane_speed_limit on that map."""
    net = Path(root) / shard["map_path"] if shard.get("map_path") else None
    if net is None or not net.is_file():
        raise ValueError(f"{root}: shard {shard.get('path')} (dataset format 1) names no map "
                         f"file in maps/ ({net}): regenerate the dataset with sng-world generate")
    return replace(sample, map_id=maps.map_id(net),
                   speed_limit_mps=ego_lane_speed_limit(sample, lane_speed_limits(net)))


def load_scenes(root: Path, split: str = DEFAULT_SPLIT, limit: int | None = None,
                progress: bool = False) -> tuple[list[Scene], list[Sample]]:
    """Scenes (``scoring_scene``) and their samples of one split; `limit` takes that many spread
    evenly. Format-1 samples are upgraded first (``legacy_fields``). ``progress``: a progress
    bar on stderr."""
    ds = SampleDataset(root, split)
    n = len(ds)
    if n == 0:
        raise ValueError(f"{root}: split {split!r} has no samples; splits with samples: "
                         f"{_with_data(_split_counts(ds.manifest))}")
    if limit is not None and limit < 1:
        raise ValueError(f"--limit must be >= 1, got {limit}")
    version = ds.manifest.get("format_version")
    if version not in (1, FORMAT_VERSION):
        raise ValueError(f"{root}: dataset format_version {version!r}; this tool reads 1 and "
                         f"{FORMAT_VERSION}")
    idx = (np.linspace(0, n - 1, min(limit, n)).round().astype(int) if limit
           else np.arange(n))
    # The shards of the split in SampleDataset's order (format 1: their map_path).
    shards = [s for s in ds.manifest["shards"] if s["split"] == split]
    starts = np.cumsum([0] + [int(s["samples"]) for s in shards]).tolist()
    samples, scenes = [], []
    for i in tqdm(idx, desc=f"load {split}", unit="sample", disable=not progress,
                  mininterval=2.0, file=sys.stderr):
        sample = ds[int(i)]
        if version == 1:
            shard = shards[min(bisect.bisect_right(starts, int(i)) - 1, len(shards) - 1)]
            sample = legacy_fields(sample, Path(root), shard)
        elif not sample.map_id:
            raise ValueError(f"{root}: sample {sample.scene_id}@{sample.t:.1f} has no map_id "
                             f"(dataset format {version} records it)")
        samples.append(sample)
        scenes.append(scoring_scene(sample, map_file(root, sample.map_id)))
    return scenes, samples
