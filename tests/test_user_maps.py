"""User maps end to end (issue 15's rough edges): a real SUMO network that ships inside the
eclipse-sumo wheel (tools/game/cross, a 20 kB crossing), as .net.xml and .net.xml.gz, through
sng-world generate / preview and into open-loop evaluation. Tiny scenes: seconds in all."""

from __future__ import annotations

import gzip
import json
import math
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from sng.eval.data import load_scenes
from sng.world import cli as world_cli
from sng.world import maps


@pytest.fixture(scope="module")
def cross_net() -> Path:
    path = Path(maps.sumo_home()) / "tools" / "game" / "cross" / "cross.net.xml"
    if not path.is_file():
        pytest.fail(f"{path}: the eclipse-sumo wheel's game map is missing")
    return path


@pytest.fixture
def cross_gz(tmp_path, cross_net) -> Path:
    out = tmp_path / "cross.net.xml.gz"
    out.write_bytes(gzip.compress(cross_net.read_bytes()))
    return out


TINY = ["--scenes", "2", "--scenes-per-map", "2", "--vehicles", "5", "--workers", "1",
        "--quiet"]


def _generate(out: Path, map_file: Path, duration_s: float = 6.0) -> int:
    return world_cli.main(["generate", "--out", str(out), "--map", str(map_file),
                           "--duration", str(duration_s), *TINY])


def test_gz_map_is_read_and_named_by_content(tmp_path, cross_net, cross_gz):
    a = maps.load_user_map(cross_net, tmp_path / "a")
    b = maps.load_user_map(cross_gz, tmp_path / "b")
    assert a.read_bytes() == cross_net.read_bytes() == b.read_bytes()
    assert a.name == b.name == f"{maps.user_map_name(cross_net)}.net.xml"
    assert a.name.startswith("cross_") and len(a.name) == len("cross_.net.xml") + 10


def test_same_name_other_content_gets_another_id(tmp_path, cross_net):
    other = tmp_path / "x" / "cross.net.xml"
    other.parent.mkdir()
    other.write_text(cross_net.read_text().replace('speed="13.89"', 'speed="13.88"', 1))
    assert maps.user_map_name(other) != maps.user_map_name(cross_net)


def test_bad_gz_is_a_clear_error(tmp_path):
    bad = tmp_path / "broken.net.xml.gz"
    bad.write_bytes(b"not gzip at all")
    with pytest.raises(ValueError, match="broken.net.xml.gz: not a readable gzip"):
        maps.load_user_map(bad, tmp_path / "out")


def test_generate_on_gz_map_copies_it_into_the_dataset(tmp_path, cross_gz, cross_net):
    out = tmp_path / "ds"
    assert _generate(out, cross_gz) == 0
    m = json.loads((out / "manifest.json").read_text())
    name = maps.user_map_name(cross_net)
    assert m["samples"] > 0
    for shard in m["shards"]:
        assert shard["map"] == name
        assert shard["map_path"] == f"maps/{name}.net.xml"
        assert (out / shard["map_path"]).read_bytes() == cross_net.read_bytes()
    # evaluation scores against the dataset's own map: the lane speed limit is the map's
    scenes, samples = load_scenes(out, "train")
    assert scenes and all(s.scene_id.startswith(f"{name}-") for s in scenes)
    assert {s.speed_limit_mps for s in scenes} == {13.89}


def test_generate_with_net_xml_inside_maps_folder_reuses_it(tmp_path, cross_net):
    out = tmp_path / "ds"
    inside = out / "maps" / f"{maps.user_map_name(cross_net)}.net.xml"
    inside.parent.mkdir(parents=True)
    shutil.copyfile(cross_net, inside)
    assert _generate(out, inside) == 0
    assert sorted(p.name for p in (out / "maps").iterdir()) == [inside.name]


def test_zero_samples_is_an_error(tmp_path, cross_net, capsys):
    out = tmp_path / "ds"
    assert _generate(out, cross_net, duration_s=1.0) == 2
    err = capsys.readouterr().err
    assert "no samples: 2 scenes on map" in err and "raise --duration" in err
    assert not (out / "manifest.json").exists()


def test_preview_reads_gz_map(tmp_path, cross_gz):
    png = tmp_path / "p.png"
    assert world_cli.main(["preview", "--out", str(png), "--map", str(cross_gz),
                           "--time", "1"]) == 0
    img = cv2.imread(str(png))
    assert img is not None and img.shape[0] >= 256 and img.shape[1] >= 512


@pytest.fixture(scope="module")
def cross_ds(tmp_path_factory, cross_net) -> Path:
    """A dataset on one user map: every scene in train (one map -> one task)."""
    out = tmp_path_factory.mktemp("cross_ds")
    assert _generate(out, cross_net) == 0
    return out


def test_openloop_picks_the_only_split_with_data(cross_ds, tmp_path, capsys):
    from sng.eval import cli as eval_cli

    assert eval_cli.main(["openloop", "--data", str(cross_ds), "--out", str(tmp_path / "ev"),
                          "--planners", "constant_velocity", "--gallery", "0", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "'val' (the default) has no samples; evaluating 'train'" in err
    assert json.loads((tmp_path / "ev" / "openloop.json").read_text())["per_scene"][
        "constant_velocity"]


def test_openloop_empty_split_names_the_splits_with_data(cross_ds, tmp_path, capsys):
    from sng.eval import cli as eval_cli

    n = json.loads((cross_ds / "manifest.json").read_text())["splits"]["train"]["samples"]
    assert eval_cli.main(["openloop", "--data", str(cross_ds), "--out", str(tmp_path / "ev"),
                          "--split", "test", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"split 'test' has no samples; splits with samples: train ({n} samples)" in err
    with pytest.raises(ValueError, match=r"splits with samples: train \("):
        load_scenes(cross_ds, "val")


def test_choose_split_without_default_and_two_splits_is_an_error(tmp_path):
    from sng.eval.data import choose_split

    shards = [{"split": "train", "samples": 4}, {"split": "test", "samples": 2}]
    (tmp_path / "manifest.json").write_text(json.dumps({"shards": shards}))
    with pytest.raises(ValueError, match=r"pass --split, splits with samples: train \(4 "
                                         r"samples\), test \(2 samples\)"):
        choose_split(tmp_path, None)
    assert choose_split(tmp_path, "test") == ("test", None)
    with pytest.raises(ValueError, match="--split: unknown 'dev'"):
        choose_split(tmp_path, "dev")


@pytest.mark.parametrize("yaw_rad", [0.0, 0.7, math.pi / 2, -2.5])
def test_gallery_ego_triangle_points_along_the_heading(yaw_rad):
    from sng.eval.report import ego_marker

    style = ego_marker(yaw_rad)
    pts = style.get_transform().transform(style.get_path().vertices)
    pts = np.unique(pts.round(9), axis=0)  # the closed path repeats its first vertex
    tip = pts[np.argmax(np.linalg.norm(pts - pts.mean(0), axis=1))] - pts.mean(0)
    assert math.atan2(tip[1], tip[0]) == pytest.approx(math.atan2(math.sin(yaw_rad),
                                                                  math.cos(yaw_rad)), abs=1e-6)


def test_gallery_file_name_has_no_colon(tmp_path):
    from sng.eval.cli import write_openloop
    from sng.eval.evaluate import evaluate_open_loop
    from sng.eval.handmade import handmade_suite
    from sng.eval.planners import ConstantVelocity

    class Named(ConstantVelocity):
        name = "model:tiny/v1"

    scenes = handmade_suite()[:2]
    write_openloop(tmp_path, scenes, evaluate_open_loop(scenes, [Named()], progress=False), 2)
    assert (tmp_path / "worst_model_tiny_v1.png").is_file()
    assert not [p for p in tmp_path.rglob("*") if ":" in p.name]


def test_two_osm_files_named_alike_get_two_maps(tmp_path):
    """Every OSM download is map.osm: the dataset's maps (and so map and scene ids) differ."""
    from sng.world.network import RoadNetwork

    a, b = tmp_path / "a" / "map.osm.pbf", tmp_path / "b" / "map.osm"
    a.parent.mkdir()
    b.parent.mkdir()
    shutil.copyfile(maps.pyrosm_extract("test_pbf"), a)  # shipped in pyrosm: no download
    maps.clip_osm(a, maps.osm_tile_bounds("test", 1, 1), b)
    na, nb = maps.load_user_map(a, tmp_path / "maps"), maps.load_user_map(b, tmp_path / "maps")
    assert na != nb and na.name.startswith("map_") and nb.name.startswith("map_")
    assert len(RoadNetwork(nb).lanes) < len(RoadNetwork(na).lanes)
