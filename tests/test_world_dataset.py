"""Generation, shards and the torch Dataset: same seed same bytes, splits, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from sng import core
from sng.eval.data import ego_lane_speed_limit, lane_speed_limits
from sng.sample import FUTURE_POSES, HISTORY_FRAMES, TAGS, Sample
from sng.world import maps
from sng.world.dataset import (
    SampleDataset,
    decode_image,
    list_collate,
    load_manifest,
    map_file,
)
from sng.world.generate import GenerateConfig, generate, plan_tasks
from sng.world.shards import FORMAT_VERSION, ShardReader, ShardWriter

TINY = dict(scenes=3, seed=5, scenes_per_map=1, max_duration_s=12.0, vehicles=30)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ds") / "a"
    generate(out, GenerateConfig(**TINY, workers=2), progress=False)
    return out


def test_manifest_counts_and_splits(tiny):
    m = load_manifest(tiny)
    assert m["format_version"] == FORMAT_VERSION == 2
    assert set(m["splits"]) == {"train", "val", "test"}
    maps_by_split = {k: set(v["maps"]) for k, v in m["splits"].items()}
    assert maps_by_split["train"].isdisjoint(maps_by_split["test"])
    assert maps_by_split["train"].isdisjoint(maps_by_split["val"])
    assert m["samples"] == sum(v["samples"] for v in m["splits"].values()) > 0
    assert set(m["tag_histogram"]) == set(TAGS)
    assert m["config"]["seed"] == TINY["seed"]
    for shard in m["shards"]:
        assert (tiny / shard["path"]).is_file()
        assert (tiny / shard["map_path"]).is_file()
    assert not list(tiny.rglob("*.partial"))


def test_same_seed_same_bytes(tiny, tmp_path):
    other = tmp_path / "b"
    generate(other, GenerateConfig(**TINY, workers=1), progress=False)
    assert (tiny / "manifest.json").read_bytes() == (other / "manifest.json").read_bytes()
    for shard in load_manifest(tiny)["shards"]:
        assert (tiny / shard["path"]).read_bytes() == (other / shard["path"]).read_bytes()


def test_samples_are_complete_and_consistent(tiny):
    ds = SampleDataset(tiny, "train")
    assert len(ds) > 5
    for i in (0, len(ds) // 2, len(ds) - 1):
        s = ds[i]
        assert isinstance(s, Sample)
        assert s.future.shape == (FUTURE_POSES, 3) and s.ego_history.shape == (HISTORY_FRAMES, 7)
        assert np.allclose(s.ego_history[-1, :3], 0.0)  # now is the origin of the ego frame
        assert decode_image(s.image_front).shape == (256, 512, 3)
        # the command is the SNG core's for this pose and route
        route = core.Route(s.route_xy, s.maneuvers)
        assert s.command == int(core.DrivingCommand(route, s.ego_pose, s.route_s))
        # the route passes under the ego
        d = np.linalg.norm(s.route_xy - s.ego_pose[:2], axis=1).min()
        assert d < 1.0
        # the future starts where the ego is heading
        assert s.future[0, 0] >= -1e-6 and abs(s.future[0, 1]) < 1.0
        assert s.drivable_area and all(p.shape[1] == 2 for p in s.drivable_area)
        assert len(s.lanes) == len(s.lane_ids) > 0
        assert s.objects_future.shape == (len(s.objects), FUTURE_POSES, 3)


def test_samples_carry_their_map_and_ego_lane_speed_limit(tiny):
    """Each written-then-read sample names the map file in maps/ it was recorded on by its
    content-hash id, and holds its ego lane's speed limit (the route's lane at route_s)."""
    m = load_manifest(tiny)
    agree = total = 0
    for shard in m["shards"]:
        net = tiny / shard["map_path"]
        limits = lane_speed_limits(net)
        reader = ShardReader(tiny / shard["path"])
        assert len(reader) > 0
        for i in range(len(reader)):
            s = reader[i]
            assert s.map_id == maps.map_id(net) and len(s.map_id) == 16
            assert map_file(tiny, s.map_id) == net.resolve()
            assert min(limits.values()) <= s.speed_limit_mps <= max(limits.values())
            # the nearest lane of the ego's heading (how format-1 data is read) mostly agrees;
            # they part inside junctions, where the route's lane is the internal one
            total += 1
            agree += ego_lane_speed_limit(s, limits) == pytest.approx(s.speed_limit_mps)
    assert agree >= 0.7 * total, (agree, total)
    with pytest.raises(ValueError, match="no map with id '0123456789abcdef' in maps/"):
        map_file(tiny, "0123456789abcdef")


def test_shards_keep_map_id_and_speed_limit_and_sample_checks_them(tmp_path, tiny):
    import dataclasses

    sample = dataclasses.replace(SampleDataset(tiny, "train")[0], map_id="00ff00ff00ff00ff",
                                 speed_limit_mps=13.89)
    with ShardWriter(tmp_path / "shard-00000.sng") as w:
        w.add(sample)
    back = ShardReader(tmp_path / "shard-00000.sng")[0]
    assert (back.map_id, back.speed_limit_mps) == ("00ff00ff00ff00ff", 13.89)
    for bad in ("grid_3", "00FF00FF00FF00FF", "00ff"):
        with pytest.raises(ValueError, match="Sample.map_id: expected 16 lowercase hex"):
            dataclasses.replace(sample, map_id=bad)
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="Sample.speed_limit_mps: must be finite and > 0"):
            dataclasses.replace(sample, speed_limit_mps=bad)


def test_dataloader_with_worker_processes(tiny):
    ds = SampleDataset(tiny, "train", transform=lambda s: torch.tensor(s.future))
    loader = torch.utils.data.DataLoader(ds, batch_size=4, num_workers=2)
    n = sum(b.shape[0] for b in loader)
    assert n == len(ds)
    raw = torch.utils.data.DataLoader(SampleDataset(tiny, "val"), batch_size=3, num_workers=2,
                                      collate_fn=list_collate)
    assert sum(len(b) for b in raw) == len(SampleDataset(tiny, "val"))


def test_bad_split_and_missing_manifest(tmp_path, tiny):
    with pytest.raises(ValueError, match="unknown 'dev'"):
        SampleDataset(tiny, "dev")
    with pytest.raises(ValueError, match="no manifest"):
        SampleDataset(tmp_path, "train")


def test_unwritable_output_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ValueError, match="cannot create output folder") as err:
        generate(blocker / "out", GenerateConfig(scenes=1), progress=False)
    assert str(blocker / "out") in str(err.value)
    with pytest.raises(ValueError, match="does not exist"):
        ShardWriter(tmp_path / "missing" / "shard-00000.sng")


def test_failed_shard_leaves_nothing_that_looks_complete(tmp_path, tiny):
    sample = SampleDataset(tiny, "train")[0]
    path = tmp_path / "shard-00000.sng"
    with pytest.raises(RuntimeError), ShardWriter(path) as w:
        w.add(sample)
        raise RuntimeError("simulation died")
    assert not path.exists() and not list(tmp_path.glob("*.partial"))
    # a shard cut short (e.g. the machine died while writing) is refused by the reader
    with ShardWriter(path) as w:
        w.add(sample)
        w.add(sample)
    data = path.read_bytes()
    cut = tmp_path / "cut.sng"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="incomplete|truncated"):
        ShardReader(cut)
    bad = tmp_path / "bad.sng"
    bad.write_bytes(b"hello world, not a shard")
    with pytest.raises(ValueError, match="bad magic"):
        ShardReader(bad)
    r = ShardReader(path)
    assert len(r) == 2 and r[1].scene_id == sample.scene_id
    with pytest.raises(IndexError):
        r[2]


def test_splits_by_map(tmp_path):
    tasks = plan_tasks(GenerateConfig(scenes=100, scenes_per_map=5))
    splits = [t.split for t in tasks]
    assert splits.count("test") == 2 and splits.count("val") == 2
    assert len({t.map_seed for t in tasks}) == len(tasks)
    assert {t.kind for t in tasks if t.split == "train"} == {"grid", "roundabout", "highway"}
    seeds = [s for t in tasks for s in t.scene_seeds]
    assert len(seeds) == len(set(seeds)) == 100


@pytest.mark.parametrize("kwargs,field", [({"scenes": 0}, "scenes"),
                                          ({"scenes_per_map": 0}, "scenes_per_map"),
                                          ({"kinds": ("moon",)}, "kinds")])
def test_bad_config(kwargs, field):
    with pytest.raises(ValueError, match=field):
        GenerateConfig(**kwargs)


def test_user_map_file_errors(tmp_path):
    empty = tmp_path / "empty.net.xml"
    empty.write_text("")
    with pytest.raises(ValueError, match="empty"):
        generate(tmp_path / "out", GenerateConfig(scenes=1, map_file=str(empty)), progress=False)
    assert not (tmp_path / "out" / "manifest.json").exists()


def _rewrite(src: Path, dst: Path, version: int, edit) -> None:
    """A copy of dataset src at dst with manifest format_version `version` and every sample
    passed through `edit` (shards rewritten, maps copied)."""
    import json
    import shutil

    shutil.copytree(src / "maps", dst / "maps")
    m = load_manifest(src)
    for shard in m["shards"]:
        (dst / shard["path"]).parent.mkdir(parents=True, exist_ok=True)
        reader = ShardReader(src / shard["path"])
        with ShardWriter(dst / shard["path"]) as w:
            for i in range(len(reader)):
                w.add(edit(reader[i]))
    (dst / "manifest.json").write_text(json.dumps({**m, "format_version": version}))


def test_openloop_scores_a_sample_on_its_map_and_limit_and_reads_format_1(tiny, tmp_path):
    import dataclasses

    from sng.eval.data import SCORING_RADIUS_M, load_scenes

    scenes, samples = load_scenes(tiny, "val")
    assert len(scenes) == len(SampleDataset(tiny, "val")) > 0
    net = tiny / next(s["map_path"] for s in load_manifest(tiny)["shards"] if s["split"] == "val")
    for scene, sample in zip(scenes, samples):
        assert scene.speed_limit_mps == sample.speed_limit_mps
        # the map's area out to the scoring radius, not the sample's own 60 m
        far = max(float(np.abs(p - sample.ego_pose[:2]).max()) for p in scene.drivable_area)
        assert far > 60.0 + 5.0 and far <= SCORING_RADIUS_M + 60.0
        assert sample.map_id == maps.map_id(net)
    # format 1: no map_id / limit in the samples; read from the manifest and the map
    old = tmp_path / "v1"
    _rewrite(tiny, old, 1, lambda s: dataclasses.replace(s, map_id="", speed_limit_mps=None))
    old_scenes, old_samples = load_scenes(old, "val")
    assert [s.map_id for s in old_samples] == [s.map_id for s in samples]
    limits = lane_speed_limits(net)
    assert [s.speed_limit_mps for s in old_scenes] == [ego_lane_speed_limit(s, limits)
                                                       for s in samples]
    for a, b in zip(old_scenes, scenes):
        assert len(a.drivable_area) == len(b.drivable_area)
        assert all(np.array_equal(p, q) for p, q in zip(a.drivable_area, b.drivable_area))


def test_openloop_dataset_errors_name_what_is_missing(tiny, tmp_path):
    import dataclasses
    import json
    import shutil

    from sng.eval.data import load_scenes

    no_id = tmp_path / "no_id"
    _rewrite(tiny, no_id, FORMAT_VERSION, lambda s: dataclasses.replace(s, map_id=""))
    with pytest.raises(ValueError, match=r"has no map_id \(dataset format 2 records it\)"):
        load_scenes(no_id, "val")
    future = tmp_path / "v3"
    _rewrite(tiny, future, 3, lambda s: s)
    with pytest.raises(ValueError, match="dataset format_version 3; this tool reads 1 and 2"):
        load_scenes(future, "val")
    v1 = tmp_path / "v1"
    _rewrite(tiny, v1, 1, lambda s: dataclasses.replace(s, map_id="", speed_limit_mps=None))
    shutil.rmtree(v1 / "maps")
    with pytest.raises(ValueError, match="names no map file in maps/.*regenerate the dataset"):
        load_scenes(v1, "val")
    altered = tmp_path / "altered"
    _rewrite(tiny, altered, FORMAT_VERSION, lambda s: s)
    for net in (altered / "maps").glob("*.net.xml"):
        net.write_text(net.read_text() + "<!-- edited -->\n")
    with pytest.raises(ValueError, match="no map with id .* in maps/"):
        load_scenes(altered, "val")
    assert json.loads((altered / "manifest.json").read_text())["format_version"] == 2
